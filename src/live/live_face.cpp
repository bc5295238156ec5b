#include "facetrack/live/live_face.hpp"

#include <algorithm>
#include <cmath>

#include "facetrack/core/error.hpp"
#include "facetrack/core/geometry3d.hpp"

namespace facetrack {

void LiveFaceOptions::validate() const {
  if (!(ease_seconds >= 0 && ease_seconds <= 60))
    throw Error("live face: ease_seconds must be in [0, 60] (" + std::to_string(ease_seconds) + ")");
}

Eigen::Quaterniond head_rotation_in_face_axes(const Eigen::Vector3d& camera_rotation) {
  const Eigen::Matrix3d flip = Eigen::Vector3d(1, -1, -1).asDiagonal();
  Eigen::Quaterniond q(Eigen::Matrix3d(flip * euler_to_matrix(camera_rotation) * flip));
  q.normalize();
  return q;
}

LiveFaceState::LiveFaceState(std::size_t num_blendshapes, LiveFaceOptions options) : options_(options) {
  options_.validate();
  face_.values.assign(num_blendshapes, 0.0);
  last_values_ = face_.values;
}

namespace {

bool has_face(const FrameResult& frame, std::size_t num_blendshapes) {
  if (!frame.success || frame.coefficients.size() != num_blendshapes || !frame.rotation.allFinite()) return false;
  return std::all_of(frame.coefficients.begin(), frame.coefficients.end(), [](double c) { return std::isfinite(c); });
}

}  // namespace

const LiveFace& LiveFaceState::update(const FrameResult& frame) {
  face_.time = frame.timestamp;
  if (has_face(frame, face_.values.size())) {
    face_.tracked = true;
    face_.values = frame.coefficients;
    face_.head = head_rotation_in_face_axes(frame.rotation);
    last_values_ = face_.values;
    last_head_ = face_.head;
    last_tracked_time_ = frame.timestamp;
    return face_;
  }
  // The easing runs from the last tracked frame, so the first frame without a face already
  // moves towards neutral (and a sequence that starts without one is neutral).
  face_.tracked = false;
  const double elapsed = std::isfinite(frame.timestamp) && std::isfinite(last_tracked_time_)
                             ? frame.timestamp - last_tracked_time_
                             : options_.ease_seconds;
  const double w = options_.ease_seconds > 0 ? std::clamp(elapsed / options_.ease_seconds, 0.0, 1.0) : 1.0;
  const double s = w * w * (3 - 2 * w);  // smoothstep: no jump at either end
  for (std::size_t j = 0; j < face_.values.size(); ++j) face_.values[j] = (1 - s) * last_values_[j];
  face_.head = last_head_.slerp(s, Eigen::Quaterniond::Identity()).normalized();
  return face_;
}

}  // namespace facetrack
