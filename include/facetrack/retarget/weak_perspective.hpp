#pragma once
// The weak-perspective camera of the paper's eq. 20: image = sigma * R(p)_xy + T.
//
// Conventions (the same as the pose columns of the tracking CSV, tracking_csv.hpp):
// - 3D face points p are in the avatar's axes (+y up, +z out of the face towards the camera,
//   +x to the subject's left); F = diag(1, -1, -1) turns them into camera axes (x right, y
//   down, z away from the camera), so a face with R = I looks straight at the camera, upright.
// - R = Rx(rx) * Ry(ry) * Rz(rz) in camera axes; rotation = (rx, ry, rz) in radians: pitch
//   (positive looks down), yaw, roll.
// - image point = scale * (R * F * p)_xy + translation, in 0-based pixels.

#include <Eigen/Core>
#include <string>

#include "facetrack/core/geometry.hpp"
#include "facetrack/retarget/avatar.hpp"

namespace facetrack {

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

struct PoseFitResult {
  WeakPerspectivePose pose;
  bool converged = false;
  std::string message;  // Ceres' termination report
  double rms = 0.0;     // weighted RMS reprojection error, pixels
};

// Levenberg-Marquardt (Ceres) over rotation, scale and translation from `initial`.
PoseFitResult fit_pose(const Points3D& points, const Shape2D& image, const Eigen::VectorXd& weights,
                       const WeakPerspectivePose& initial, int max_iterations = 20);

}  // namespace facetrack
