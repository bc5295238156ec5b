#pragma once
// The 3D face geometry that the tracker's head pose and the retargeter share: 3D points, the
// weak-perspective camera of the paper's eq. 20 (image = sigma * R(p)_xy + T), its closed-form
// fit, and the reader of the 3D landmark files that come with an avatar.
//
// Conventions (the pose columns of the tracking CSV, tracking_csv.hpp, are these):
// - 3D face points p are in the avatar's axes (+y up, +z out of the face towards the camera,
//   +x to the subject's left), as the ICT face and its landmark files have them. F =
//   diag(1, -1, -1) turns them into camera axes (x right, y down, z away from the camera), so a
//   face with R = I looks straight at the camera, upright.
// - R = Rx(rx) * Ry(ry) * Rz(rz) in camera axes; rotation = (rx, ry, rz) in radians: pitch
//   (positive looks down), yaw (positive turns the nose towards the image's left, the
//   subject's right), roll.
// - image point = scale * (R * F * p)_xy + translation, in 0-based pixels.
//
// The iterative refinement of a pose (Levenberg-Marquardt) is the retargeter's
// (facetrack/retarget/pose_fit.hpp).

#include <Eigen/Core>
#include <filesystem>

#include "facetrack/core/geometry.hpp"

namespace facetrack {

// N x 3 points, one per row (row-major: the memory is x0 y0 z0 x1 ...).
using Points3D = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;

struct WeakPerspectivePose {
  Eigen::Vector3d rotation = Eigen::Vector3d::Zero();  // (rx, ry, rz), radians
  double scale = 1.0;                                  // pixels per model unit
  Eigen::Vector2d translation = Eigen::Vector2d::Zero();

  // R * F: the model-to-camera rotation.
  Eigen::Matrix3d model_rotation() const;
  Shape2D project(const Points3D& points) const;
  // Camera-axis depth (z, growing away from the camera) of the rotated points, unscaled.
  Eigen::VectorXd depth(const Points3D& points) const;
};

// R = Rx(e.x) * Ry(e.y) * Rz(e.z) and back (e.y in [-pi/2, pi/2]).
Eigen::Matrix3d euler_to_matrix(const Eigen::Vector3d& euler);
Eigen::Vector3d matrix_to_euler(const Eigen::Matrix3d& rotation);
// The angle of R_a^T R_b, in radians.
double rotation_distance(const Eigen::Vector3d& euler_a, const Eigen::Vector3d& euler_b);

// A closed-form pose: the weighted least-squares affine camera from `points` to `image`, made
// the nearest scaled rotation. `weights` (one per point, or empty for all 1) weigh the squared
// residuals. Needs at least 4 points not all in a plane.
WeakPerspectivePose initial_pose(const Points3D& points, const Shape2D& image, const Eigen::VectorXd& weights = {});

// The 68 iBUG landmarks of a 3D landmark file such as an ICT avatar's ibug68_mean_neutral.txt
// (the mean head): one point a line, "vertex_id x y z" or "x y z", blank lines and '#' comments
// skipped. The points keep the file's units and axes (avatar axes, above). Throws Error naming
// the file, and the line where one is wrong.
Points3D read_landmarks_3d(const std::filesystem::path& path);

}  // namespace facetrack
