// The retargeter's Ceres cost functions against numeric derivatives (ceres::GradientChecker).

#include <ceres/ceres.h>
#include <ceres/gradient_checker.h>

#include <catch2/catch.hpp>
#include <random>

#include "facetrack/core/geometry3d.hpp"
#include "retarget/cost_functions.hpp"
#include "retarget_fixtures.hpp"

using namespace facetrack;
using namespace facetrack::testing;

namespace {

bool check(const ceres::CostFunction* cost, std::vector<double*> parameters, std::string& report) {
  ceres::NumericDiffOptions numeric;
  const std::vector<const ceres::Manifold*>* no_manifolds = nullptr;
  ceres::GradientChecker checker(cost, no_manifolds, numeric);
  ceres::GradientChecker::ProbeResults results;
  const bool ok = checker.Probe(parameters.data(), 1e-7, &results);
  report = results.error_log;
  return ok && results.return_value;
}

}  // namespace

TEST_CASE("projection_rows are the first two rows of R F") {
  const Eigen::Vector3d e(0.3, -0.4, 0.2);
  double rows[6];
  costs::projection_rows(e.data(), rows);
  WeakPerspectivePose pose;
  pose.rotation = e;
  const Eigen::Matrix3d rf = pose.model_rotation();
  for (int k = 0; k < 6; ++k) CHECK(rows[k] == Approx(rf(k / 3, k % 3)).margin(1e-15));
}

TEST_CASE("PoseReprojection's automatic derivatives match numeric ones") {
  const Points3D points = face_points();
  WeakPerspectivePose pose;
  pose.rotation = Eigen::Vector3d(0.2, -0.3, 0.1);
  pose.scale = 9.0;
  pose.translation = Eigen::Vector2d(100, 80);
  Shape2D targets = pose.project(points);
  targets.array() += 1.5;
  const Eigen::VectorXd sqrt_w = Eigen::VectorXd::LinSpaced(68, 0.5, 1.0);
  std::unique_ptr<ceres::CostFunction> cost(
      costs::PoseReprojection::create(points.data(), targets.data(), sqrt_w.data(), 68, 1.3));
  double euler[3] = {0.25, -0.2, 0.05}, st[3] = {8.5, 98, 83};
  std::string report;
  CHECK(check(cost.get(), {euler, st}, report));
  INFO(report);
}

TEST_CASE("JointReprojection's analytic derivatives match numeric ones, and its residuals PoseReprojection's") {
  const Points3D points = face_points();
  const auto deltas = random_deltas(points, 5, 9);
  Eigen::MatrixXd basis(204, 5);
  for (int k = 0; k < 5; ++k)
    basis.col(k) = Eigen::Map<const Eigen::VectorXd>(deltas[static_cast<std::size_t>(k)].data(), 204);
  Shape2D targets(68, 2);
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(50, 150);
  for (Eigen::Index i = 0; i < targets.size(); ++i) targets.data()[i] = u(rng);
  const Eigen::VectorXd sqrt_w = Eigen::VectorXd::LinSpaced(68, 0.5, 1.0);
  const costs::JointReprojection cost(points.data(), &basis, targets.data(), sqrt_w.data(), 68, 0.7);
  double euler[3] = {0.25, -0.2, 0.05}, st[3] = {8.5, 98, 83}, b[5] = {0.1, 0.5, 0.9, 0.0, 0.3};
  std::string report;
  CHECK(check(&cost, {euler, st, b}, report));
  INFO(report);

  // Same residuals as the pose-only cost on the blended shape.
  Points3D blended = points;
  for (int k = 0; k < 5; ++k) blended += b[k] * deltas[static_cast<std::size_t>(k)];
  std::unique_ptr<ceres::CostFunction> pose_cost(
      costs::PoseReprojection::create(blended.data(), targets.data(), sqrt_w.data(), 68, 0.7));
  std::vector<double> r1(136), r2(136);
  const double* p1[] = {euler, st, b};
  const double* p2[] = {euler, st};
  REQUIRE(cost.Evaluate(p1, r1.data(), nullptr));
  REQUIRE(pose_cost->Evaluate(p2, r2.data(), nullptr));
  for (int k = 0; k < 136; ++k)
    CHECK(r1[static_cast<std::size_t>(k)] == Approx(r2[static_cast<std::size_t>(k)]).margin(1e-10));
}

TEST_CASE("LinearResidual's derivatives match numeric ones") {
  Eigen::MatrixXd j(7, 4);
  j.setRandom();
  Eigen::VectorXd offset = Eigen::VectorXd::LinSpaced(7, -1, 1);
  const costs::LinearResidual cost(j, offset);
  double x[4] = {0.1, -0.2, 0.3, 0.7};
  std::string report;
  CHECK(check(&cost, {x}, report));
  INFO(report);
}
