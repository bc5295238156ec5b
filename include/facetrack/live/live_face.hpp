#pragma once
// What a live output sends for each frame: the retargeted face as a receiving application must
// get it. A tracked frame gives its coefficients and head rotation as they are; a frame without a
// face (lost, or a failed solve) never repeats stale values or passes a NaN on: the face eases
// from the last tracked expression and head rotation to the neutral one (all coefficients 0, the
// head straight) over LiveFaceOptions::ease_seconds, and stays there until a face comes back.
//
// The head rotation is kept in the face's own axes (avatar axes of facetrack/core/geometry3d.hpp,
// which are glTF's and ARKit's face-anchor axes: +x the face's left, +y up, +z out of the face),
// so that each output converts it once: Unity's left-handed axes for VMC (vmc.hpp), yaw, pitch
// and roll for the Live Link Face CSV (livelink_csv.hpp).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "facetrack/core/tracking_csv.hpp"

namespace facetrack {

struct LiveFaceOptions {
  // A lost face reaches the neutral pose this many seconds after the last tracked frame
  // (smoothstep, timed from the last tracked frame); 0: at once.
  double ease_seconds = 0.5;

  void validate() const;  // throws Error
};

// The head rotation of a tracking-CSV pose (rotation = (rx, ry, rz), radians, camera axes) in the
// face's own axes: M = F R F with F = diag(1, -1, -1).
Eigen::Quaterniond head_rotation_in_face_axes(const Eigen::Vector3d& camera_rotation);

struct LiveFace {
  bool tracked = false;                                      // the frame had a face with coefficients
  double time = 0.0;                                         // the frame's timestamp, seconds
  std::vector<double> values;                                // one per blendshape, finite
  Eigen::Quaterniond head = Eigen::Quaterniond::Identity();  // face axes, unit
};

// Follows a sequence of retargeted frames (FrameResult from SequenceRetargeter, timestamps
// increasing) and gives, for each, what the live outputs send.
class LiveFaceState {
 public:
  LiveFaceState(std::size_t num_blendshapes, LiveFaceOptions options = {});

  // A frame counts as tracked when success is set and it has num_blendshapes finite
  // coefficients; otherwise the face eases towards neutral from the last tracked one.
  const LiveFace& update(const FrameResult& frame);
  const LiveFace& current() const { return face_; }

 private:
  LiveFaceOptions options_;
  LiveFace face_;
  // The last tracked face, where an easing starts.
  std::vector<double> last_values_;
  Eigen::Quaterniond last_head_ = Eigen::Quaterniond::Identity();
  double last_tracked_time_ = -1e300;  // none yet: neutral at once
};

}  // namespace facetrack
