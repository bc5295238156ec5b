// The coefficient step's box-constrained quadratic program (src/retarget/box_qp.hpp).
#include <Eigen/QR>
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "retarget/box_qp.hpp"

using namespace facetrack;

namespace {

// A random symmetric positive definite matrix with condition number about `condition`.
Eigen::MatrixXd random_spd(int n, double condition, std::mt19937& rng) {
  std::normal_distribution<double> normal;
  Eigen::MatrixXd a(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) a(i, j) = normal(rng);
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(a);
  const Eigen::MatrixXd q = qr.householderQ();
  Eigen::VectorXd eigenvalues(n);
  for (int i = 0; i < n; ++i) eigenvalues(i) = std::pow(condition, -static_cast<double>(i) / (n - 1));
  return q * eigenvalues.asDiagonal() * q.transpose();
}

// The largest violation of the optimality conditions of min 0.5 x'Hx + g'x over [lower, upper]^n.
double kkt_violation(const Eigen::MatrixXd& h, const Eigen::VectorXd& g, double lower, double upper,
                     const Eigen::VectorXd& x) {
  const Eigen::VectorXd gradient = h * x + g;
  double worst = 0;
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    if (x(i) < lower - 1e-12 || x(i) > upper + 1e-12) return 1e30;  // outside the box
    const bool at_lower = x(i) <= lower, at_upper = x(i) >= upper;
    const double violation = at_lower ? -gradient(i) : at_upper ? gradient(i) : std::abs(gradient(i));
    worst = std::max(worst, violation);
  }
  return worst;
}

}  // namespace

TEST_CASE("box QP: an interior minimum is the unconstrained one") {
  std::mt19937 rng(3);
  const Eigen::MatrixXd h = random_spd(10, 100.0, rng);
  const Eigen::VectorXd truth = Eigen::VectorXd::LinSpaced(10, -0.4, 0.8);
  const Eigen::VectorXd g = -h * truth;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(10);
  const BoxQpResult r = solve_box_qp(h, g, -1.0, 1.0, &x);
  CHECK(r.converged);
  CHECK((x - truth).cwiseAbs().maxCoeff() < 1e-9);
}

TEST_CASE("box QP: the minimiser on the bounds satisfies the optimality conditions, from any start") {
  std::mt19937 rng(7);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 50; ++trial) {
    const int n = 42;  // the retargeter's solved shapes
    const Eigen::MatrixXd h = random_spd(n, trial % 2 ? 1e4 : 10.0, rng);
    Eigen::VectorXd g(n);
    for (int i = 0; i < n; ++i) g(i) = 2 * normal(rng);
    Eigen::VectorXd start(n);
    for (int i = 0; i < n; ++i) start(i) = trial % 3 == 0 ? 0.0 : 3 * normal(rng);  // also outside the box
    Eigen::VectorXd x = start;
    const BoxQpResult r = solve_box_qp(h, g, 0.0, 1.0, &x);
    INFO("trial " << trial << ": " << r.iterations << " active-set changes");
    REQUIRE(r.converged);
    CHECK(kkt_violation(h, g, 0.0, 1.0, x) < 1e-8);
    // The objective is no higher than at any of a few other points of the box.
    const auto objective = [&](const Eigen::VectorXd& v) { return 0.5 * v.dot(h * v) + g.dot(v); };
    for (int k = 0; k < 5; ++k) {
      Eigen::VectorXd other = x;
      for (int i = 0; i < n; ++i) other(i) = std::clamp(x(i) + 0.05 * normal(rng), 0.0, 1.0);
      CHECK(objective(x) <= objective(other) + 1e-12);
    }
  }
}

TEST_CASE("box QP: the iteration limit is reported, not hidden") {
  std::mt19937 rng(11);
  const Eigen::MatrixXd h = random_spd(20, 10.0, rng);
  const Eigen::VectorXd g = Eigen::VectorXd::Constant(20, -5.0);
  // Every variable starts on its lower bound, which one change cannot undo.
  Eigen::VectorXd x = Eigen::VectorXd::Zero(20);
  const BoxQpResult r = solve_box_qp(h, g, 0.0, 1.0, &x, 1);
  CHECK_FALSE(r.converged);
  CHECK(r.iterations == 1);
  CHECK(x.minCoeff() >= 0.0);
  CHECK(x.maxCoeff() <= 1.0);
}
