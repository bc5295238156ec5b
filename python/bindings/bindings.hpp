#pragma once
// The parts of the module facetrack._facetrack (module.cpp puts them together), one per
// library module they bind. Each adds its classes to `m`.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <filesystem>
#include <mutex>
#include <utility>

namespace facetrack::python {

namespace py = pybind11;

void bind_fit_options(py::module_& m);  // the fit's enums and FitOptions
void bind_track(py::module_& m);        // FaceModel, ImageAligner, Tracker and their options and results
void bind_retarget(py::module_& m);     // Avatar, Animator and the animation options

// The shipped file `name` of models/ for this module: where `cmake --install` put it beside an
// installed module (<prefix>/share/facetrack/models, which the library's own search does not
// see when the running program is a python3 from another prefix), else the library's search
// `library_default` (default_model_path or default_animation_prior_path: the environment
// variable `env`, which is then also honoured first, the executable's prefix, the source tree).
std::filesystem::path shipped_file(const char* name, const char* env, std::filesystem::path (*library_default)());

// The pose columns of ft-track's tracking CSV, pose_Rx, pose_Ry, pose_Rz (radians), pose_scale,
// pose_Tx, pose_Ty (pixels), as a new float64 array: of a WeakPerspectivePose (the tracker's) or
// a FrameResult (the retargeter's).
template <typename Pose>
py::array_t<double> pose_columns(const Pose& pose) {
  py::array_t<double> row(6);
  double* v = row.mutable_data();
  v[0] = pose.rotation.x(), v[1] = pose.rotation.y(), v[2] = pose.rotation.z();
  v[3] = pose.scale, v[4] = pose.translation.x(), v[5] = pose.translation.y();
  return row;
}

// A library object that keeps per-video or per-image state (a Tracker, an ImageAligner, a
// SequenceRetargeter), used from Python with the GIL released: one call at a time, whatever
// Python threads share it.
template <typename T>
class Guarded {
 public:
  template <typename... Args>
  explicit Guarded(Args&&... args) : object_(std::forward<Args>(args)...) {}

  // Runs `work(object)` under the lock, with the GIL released.
  template <typename Work>
  auto run(Work&& work) {
    py::gil_scoped_release release;
    std::lock_guard<std::mutex> lock(mutex_);
    return work(object_);
  }
  // Runs `work(object)` under the lock with the GIL held (reads that make Python objects). The
  // lock is waited for without the GIL, so no thread ever holds the GIL while it waits.
  template <typename Work>
  auto read(Work&& work) {
    std::unique_lock<std::mutex> lock(mutex_, std::defer_lock);
    {
      py::gil_scoped_release release;
      lock.lock();
    }
    return work(object_);
  }
  // The object without the lock, for what never changes after construction.
  const T& unguarded() const { return object_; }

 private:
  T object_;
  std::mutex mutex_;
};

}  // namespace facetrack::python
