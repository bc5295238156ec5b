#pragma once
// The weak-perspective pose (facetrack/core/geometry3d.hpp: its conventions and its closed-form
// start) refined by Levenberg-Marquardt, as the retargeter and the 3D landmark fit need it.

#include <Eigen/Core>
#include <string>

#include "facetrack/core/geometry.hpp"
#include "facetrack/core/geometry3d.hpp"

namespace facetrack {

struct PoseFitResult {
  WeakPerspectivePose pose;
  bool converged = false;
  std::string message;  // Ceres' termination report
  double rms = 0.0;     // weighted RMS reprojection error, pixels
};

// Levenberg-Marquardt (Ceres) over rotation, scale and translation from `initial`. `weights`
// (one per point, or empty for all 1) weigh the squared residuals.
PoseFitResult fit_pose(const Points3D& points, const Shape2D& image, const Eigen::VectorXd& weights,
                       const WeakPerspectivePose& initial, int max_iterations = 20);

}  // namespace facetrack
