#include "facetrack/retarget/weak_perspective.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "facetrack/core/check.hpp"
#include "facetrack/core/error.hpp"
#include "retarget/cost_functions.hpp"

namespace facetrack {

Eigen::Matrix3d euler_to_matrix(const Eigen::Vector3d& e) {
  const Eigen::Matrix3d rx = Eigen::AngleAxisd(e.x(), Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Matrix3d ry = Eigen::AngleAxisd(e.y(), Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Matrix3d rz = Eigen::AngleAxisd(e.z(), Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return rx * ry * rz;
}

Eigen::Vector3d matrix_to_euler(const Eigen::Matrix3d& r) {
  // R = Rx Ry Rz has R(0,2) = sin(ry), R(1,2) = -sin(rx) cos(ry), R(2,2) = cos(rx) cos(ry),
  // R(0,1) = -cos(ry) sin(rz), R(0,0) = cos(ry) cos(rz).
  const double ry = std::asin(std::clamp(r(0, 2), -1.0, 1.0));
  return {std::atan2(-r(1, 2), r(2, 2)), ry, std::atan2(-r(0, 1), r(0, 0))};
}

double rotation_distance(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return Eigen::AngleAxisd(euler_to_matrix(a).transpose() * euler_to_matrix(b)).angle();
}

Eigen::Matrix3d WeakPerspectivePose::model_rotation() const {
  return euler_to_matrix(rotation) * Eigen::Vector3d(1, -1, -1).asDiagonal();
}

Shape2D WeakPerspectivePose::project(const Points3D& points) const {
  const Eigen::Matrix<double, 2, 3> rows = model_rotation().topRows<2>();
  Shape2D out(points.rows(), 2);
  for (Eigen::Index i = 0; i < points.rows(); ++i)
    out.row(i) = (scale * (rows * points.row(i).transpose()) + translation).transpose();
  return out;
}

Eigen::VectorXd WeakPerspectivePose::depth(const Points3D& points) const {
  return points * model_rotation().row(2).transpose();
}

WeakPerspectivePose initial_pose(const Points3D& points, const Shape2D& image, const Eigen::VectorXd& weights) {
  FACETRACK_CHECK(points.rows() == image.rows() && points.rows() >= 4);
  const Eigen::Index n = points.rows();
  const Eigen::VectorXd w = weights.size() == n ? weights : Eigen::VectorXd::Ones(n);
  const double total = w.sum();
  const Eigen::RowVector3d mean3 = (w.transpose() * points) / total;
  const Eigen::RowVector2d mean2 = (w.transpose() * image) / total;
  const Eigen::MatrixXd x = points.rowwise() - mean3;
  const Eigen::MatrixXd s = image.rowwise() - mean2;
  // Weighted least squares s = x A^T: A^T = (x^T W x)^-1 x^T W s.
  const Eigen::Matrix3d xtx = x.transpose() * w.asDiagonal() * x;
  const Eigen::Matrix<double, 3, 2> at = xtx.ldlt().solve(x.transpose() * w.asDiagonal() * s);
  const Eigen::Matrix<double, 2, 3> a = at.transpose();
  // Nearest scaled orthonormal rows: A = U S V^T -> sigma = mean(S), rows = U V^T.
  // (Dynamic sizes: GCC 12 warns about Eigen's fixed-size 2 x 3 SVD internals.)
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(Eigen::MatrixXd(a), Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::Matrix<double, 2, 3> rows = svd.matrixU() * svd.matrixV().transpose();
  Eigen::Matrix3d rf;
  rf.row(0) = rows.row(0);
  rf.row(1) = rows.row(1);
  rf.row(2) = rows.row(0).cross(rows.row(1));
  WeakPerspectivePose pose;
  pose.scale = svd.singularValues().mean();
  // rf = R F, so R = rf F (F is its own inverse).
  pose.rotation = matrix_to_euler(rf * Eigen::Vector3d(1, -1, -1).asDiagonal());
  const Eigen::Vector2d projected_mean = pose.scale * rows * mean3.transpose();
  pose.translation = mean2.transpose() - projected_mean;
  return pose;
}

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
