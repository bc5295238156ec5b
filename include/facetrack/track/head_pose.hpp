#pragma once
// Head pose from 2D landmarks: a rigid 3D face (the 68 iBUG points of a mean head) fitted under
// weak perspective, in closed form. The convention is the tracking CSV's (tracking_csv.hpp):
//
//     image point = scale * (R * p)_xy + translation,   R = Rx(pitch) * Ry(yaw) * Rz(roll),
//
// for a 3D point p in camera axes (x right, y down, z away from the camera).

#include <Eigen/Core>
#include <filesystem>

#include "facetrack/core/geometry.hpp"

namespace facetrack {

using Points3D68 = Eigen::Matrix<double, Eigen::Dynamic, 3>;

struct HeadPose {
  Eigen::Vector3d rotation = Eigen::Vector3d::Zero();  // pitch (Rx), yaw (Ry), roll (Rz), radians
  double scale = 0.0;                                  // pixels per 3D unit
  Eigen::Vector2d translation = Eigen::Vector2d::Zero();
  double residual = 0.0;  // RMS reprojection error of the points used / inter-ocular distance
};

class HeadPoseEstimator {
 public:
  HeadPoseEstimator() = default;
  // `face`: 68 x 3 points in camera axes (x right, y down, z away from the camera).
  explicit HeadPoseEstimator(Points3D68 face);
  // Reads the ICT "vertex_id x y z" file of the avatar folder (../shared/avatars/ict-face/
  // ibug68_mean_neutral.txt: y up, z towards the camera) and converts it to camera axes.
  // Throws Error naming file:line.
  static HeadPoseEstimator load_ict_landmarks(const std::filesystem::path& path);

  bool empty() const { return face_.rows() == 0; }
  // The pose of a 68-point image shape. The jaw (points 0-16) is left out: a tracker's jaw points
  // slide along the silhouette as the head turns, the 3D face's do not.
  HeadPose estimate(const Shape2D& shape) const;
  // Where the 3D face's points land under `pose` (for drawing).
  Shape2D project(const HeadPose& pose) const;
  // The rotation matrix of a pose.
  static Eigen::Matrix3d rotation_matrix(const Eigen::Vector3d& pitch_yaw_roll);

 private:
  Points3D68 face_;
};

}  // namespace facetrack
