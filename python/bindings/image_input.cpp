#include "image_input.hpp"

#include <climits>
#include <string>

#include "facetrack/core/error.hpp"
#include "facetrack/core/image.hpp"

namespace facetrack::python {

namespace {

int opencv_depth(const py::dtype& dtype) {
  if (dtype.is(py::dtype::of<std::uint8_t>())) return CV_8U;
  if (dtype.is(py::dtype::of<std::uint16_t>())) return CV_16U;
  if (dtype.is(py::dtype::of<float>())) return CV_32F;
  if (dtype.is(py::dtype::of<double>())) return CV_64F;
  throw Error("image: unsupported dtype " + dtype.attr("name").cast<std::string>() +
              " (uint8, or uint16, float32 or float64)");
}

// Whether cv::Mat can take the array's memory as it is: pixels contiguous within each row, and
// rows one positive stride apart.
bool rows_are_contiguous(const py::array& array, int channels) {
  const py::ssize_t item = array.itemsize();
  if (array.ndim() == 3 && array.strides(2) != item) return false;
  const py::ssize_t pixel = item * channels;
  if (array.strides(1) != pixel) return false;
  return array.strides(0) >= pixel * array.shape(1) && array.strides(0) % item == 0;
}

}  // namespace

ImageView view_image(py::handle image) {
  if (!py::isinstance<py::array>(image))
    throw Error("image: expected a numpy array (HxW grey or HxWx3 BGR, uint8), got a " +
                py::str(py::type::of(image).attr("__name__")).cast<std::string>());
  auto array = py::reinterpret_borrow<py::array>(image);
  const int depth = opencv_depth(array.dtype());
  if (array.ndim() != 2 && array.ndim() != 3)
    throw Error("image: expected HxW (grey) or HxWx3 (BGR), got an array of " + std::to_string(array.ndim()) +
                " dimensions");
  const py::ssize_t channels = array.ndim() == 3 ? array.shape(2) : 1;
  if (channels < 1 || channels > 4)
    throw Error("image: " + std::to_string(channels) + " channels (1, 3 or 4: grey, BGR or BGRA)");
  const py::ssize_t rows = array.shape(0), cols = array.shape(1);
  if (rows == 0 || cols == 0)
    throw Error("image: empty image (" + std::to_string(rows) + " x " + std::to_string(cols) + ")");
  if (rows > INT_MAX || cols > INT_MAX) throw Error("image: too large");
  if (!rows_are_contiguous(array, static_cast<int>(channels)))
    array = py::array::ensure(array, py::array::c_style);  // the one copy, for such views only
  cv::Mat mat(static_cast<int>(rows), static_cast<int>(cols), CV_MAKETYPE(depth, static_cast<int>(channels)),
              const_cast<void*>(array.data()), static_cast<std::size_t>(array.strides(0)));
  return {std::move(array), mat};
}

cv::Mat gray_image(const ImageView& view) {
  return to_gray8(view.mat);
}

}  // namespace facetrack::python
