#pragma once
// Images from Python: a numpy array read in place as a cv::Mat (no copy), then made 8-bit grey
// by the library's to_gray8, as ft-track makes the images and frames it reads.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <opencv2/core.hpp>

namespace facetrack::python {

namespace py = pybind11;

// A cv::Mat over a numpy array's memory, and the array that owns that memory.
struct ImageView {
  py::array owner;
  cv::Mat mat;
};

// HxW (grey) or HxWxC (C = 1, 3 or 4: grey, BGR or BGRA as cv2 gives them) of uint8, uint16
// (scaled by 1/256) or float32/float64 (in [0, 1]); the formats to_gray8 takes. Rows may be
// strided (a crop of a larger image is read in place); an array whose pixels are not contiguous
// within a row (a flipped or subsampled view) is copied once. Throws Error (with the GIL held)
// for anything else: not an array, another dtype or shape, an empty image.
ImageView view_image(py::handle image);

// view_image, then to_gray8: the 8-bit grey image the library fits. Call without the GIL (it
// touches no Python object); the view's owner keeps the memory alive.
cv::Mat gray_image(const ImageView& view);

}  // namespace facetrack::python
