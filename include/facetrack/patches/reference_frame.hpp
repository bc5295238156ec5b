#pragma once
// The reference frame in which patch experts are trained and response maps are computed: the
// face without its in-plane rotation, at a fixed scale (a chosen inter-ocular distance in
// pixels). Working there makes the patch experts and all the fitter's quantities (response
// windows, covariances, convergence tolerances) independent of the face's size in the image.

#include <opencv2/core.hpp>

#include "facetrack/core/geometry.hpp"

namespace facetrack {

class ShapeModel;

struct ReferenceFrame {
  // Model coordinates -> reference-frame pixels: the shape model's mean lands here with its
  // outer eye corners `inter_ocular` pixels apart, centred in a frame of `size`.
  SimilarityTransform model_to_frame;
  cv::Size size;
  double inter_ocular = 0.0;

  // A frame for `model` at `inter_ocular` pixels, with `margin` pixels around the mean shape's
  // bounding box (room for search windows and shape variation).
  static ReferenceFrame make(const ShapeModel& model, double inter_ocular, int margin);

  // The image -> frame similarity for a face whose model-to-image pose is `pose`.
  SimilarityTransform image_to_frame(const SimilarityTransform& pose) const;
  // Warps the image (8-bit grey) into the frame (CV_8U, bilinear, replicated border).
  cv::Mat warp(const cv::Mat& image, const SimilarityTransform& image_to_frame) const;
};

}  // namespace facetrack
