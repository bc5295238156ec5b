#include "facetrack/retarget/pose_fit.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "facetrack/core/check.hpp"
#include "facetrack/core/error.hpp"
#include "retarget/cost_functions.hpp"

namespace facetrack {

PoseFitResult fit_pose(const Points3D& points, const Shape2D& image, const Eigen::VectorXd& weights,
                       const WeakPerspectivePose& initial, int max_iterations) {
  FACETRACK_CHECK(points.rows() == image.rows());
  const int n = static_cast<int>(points.rows());
  const Eigen::VectorXd sqrt_w = (weights.size() == n ? weights : Eigen::VectorXd::Ones(n)).cwiseSqrt();
  const Shape2D targets = image;
  double euler[3] = {initial.rotation.x(), initial.rotation.y(), initial.rotation.z()};
  double st[3] = {initial.scale, initial.translation.x(), initial.translation.y()};
  ceres::Problem::Options problem_options;
  problem_options.enable_fast_removal = false;
  ceres::Problem problem(problem_options);
  problem.AddResidualBlock(costs::PoseReprojection::create(points.data(), targets.data(), sqrt_w.data(), n, 1.0),
                           nullptr, euler, st);
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = max_iterations;
  options.logging_type = ceres::SILENT;
  options.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);

  PoseFitResult result;
  // Back to the canonical range (LM may wander past +-pi).
  result.pose.rotation = matrix_to_euler(euler_to_matrix(Eigen::Vector3d(euler[0], euler[1], euler[2])));
  result.pose.scale = st[0];
  result.pose.translation = Eigen::Vector2d(st[1], st[2]);
  result.converged = summary.IsSolutionUsable() && summary.termination_type == ceres::CONVERGENCE;
  result.message = summary.message;
  result.rms = std::sqrt(2.0 * summary.final_cost / (sqrt_w.squaredNorm()));
  return result;
}

}  // namespace facetrack
