// facetrack._facetrack: the compiled part of the Python package facetrack (python/facetrack/
// __init__.py re-exports it). The bindings are thin: each class or function calls the C++ API
// as ft-track does, and the defaults are the library's.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "bindings.hpp"
#include "facetrack/core/error.hpp"
#include "image_input.hpp"

#ifndef FACETRACK_VERSION
#error "the build defines FACETRACK_VERSION (python/CMakeLists.txt)"
#endif
#if !defined(FACETRACK_PYTHON_TO_MODELS) || !defined(FACETRACK_PYTHON_BUILD_PACKAGE)
#error "the build defines FACETRACK_PYTHON_TO_MODELS and FACETRACK_PYTHON_BUILD_PACKAGE (python/CMakeLists.txt)"
#endif

namespace fs = std::filesystem;
namespace py = pybind11;

namespace facetrack::python {

fs::path shipped_file(const char* name, const char* env, fs::path (*library_default)()) {
  if (const char* value = std::getenv(env); value && *value) return library_default();
  const fs::path module_file = py::module_::import("facetrack._facetrack").attr("__file__").cast<std::string>();
  const fs::path package = module_file.parent_path();
  std::error_code ec;
  if (fs::equivalent(package, FACETRACK_PYTHON_BUILD_PACKAGE, ec)) return library_default();  // the build tree
  const fs::path installed = package / FACETRACK_PYTHON_TO_MODELS / name;
  if (fs::is_regular_file(installed, ec)) return installed.lexically_normal();
  return library_default();
}

namespace {

void bind_images(py::module_& m) {
  m.def(
      "to_gray",
      [](const py::object& image) {
        const ImageView view = view_image(image);
        cv::Mat gray;
        {
          py::gil_scoped_release release;
          gray = gray_image(view);
        }
        py::array_t<std::uint8_t> out({gray.rows, gray.cols});
        for (int y = 0; y < gray.rows; ++y) std::copy_n(gray.ptr<std::uint8_t>(y), gray.cols, out.mutable_data(y));
        return out;
      },
      py::arg("image"),
      "The 8-bit grey image that ImageAligner.align and Tracker.track fit for `image`: the library's to_gray8, as "
      "ft-track converts what it reads (BGR to grey by OpenCV's weights; uint16 scaled by 1/256; float in [0, 1]). "
      "Returns a new HxW uint8 array.");
}

// Classes defined with the scope's __name__ set to "facetrack" are named facetrack.X (in reprs,
// signatures and help()), as users import them, rather than facetrack._facetrack.X.
class PublicName {
 public:
  explicit PublicName(py::module_& m) : m_(m), name_(m.attr("__name__")) { m_.attr("__name__") = "facetrack"; }
  ~PublicName() { m_.attr("__name__") = name_; }

 private:
  py::module_& m_;
  py::object name_;
};

}  // namespace

}  // namespace facetrack::python

PYBIND11_MODULE(_facetrack, m) {
  namespace ftp = facetrack::python;
  ftp::PublicName public_name(m);
  m.doc() =
      "facetrack: face tracking (68 iBUG landmarks and the head pose) and blendshape animation. The compiled part of "
      "the package facetrack; import facetrack instead.";
  m.attr("__version__") = FACETRACK_VERSION;
  auto error = py::register_exception<facetrack::Error>(m, "Error", PyExc_RuntimeError);
  error.attr("__doc__") =
      "Bad input: a missing or corrupt file, an image or option the library cannot take. The message is the C++ "
      "library's (it names the file or option and the problem). Losing a face is not an error: it is a status.";
  ftp::bind_images(m);
  ftp::bind_fit_options(m);
  ftp::bind_track(m);
  ftp::bind_retarget(m);
}
