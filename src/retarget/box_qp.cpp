#include "retarget/box_qp.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "facetrack/core/check.hpp"

namespace facetrack {

namespace {

enum class Bound : char { Free, Lower, Upper };

std::vector<Eigen::Index> free_variables(const std::vector<Bound>& state) {
  std::vector<Eigen::Index> free;
  for (std::size_t i = 0; i < state.size(); ++i)
    if (state[i] == Bound::Free) free.push_back(static_cast<Eigen::Index>(i));
  return free;
}

// The Newton step of the free variables to the minimiser with the others held where they are.
Eigen::VectorXd newton_step(const Eigen::MatrixXd& h, const Eigen::VectorXd& gradient,
                            const std::vector<Eigen::Index>& free) {
  const Eigen::MatrixXd h_free = h(free, free);
  const Eigen::LLT<Eigen::MatrixXd> llt(h_free);
  FACETRACK_CHECK(llt.info() == Eigen::Success);
  return -llt.solve(Eigen::VectorXd(gradient(free)));
}

// The bound whose multiplier has the wrong sign by the most (the variable would move into the
// box if released), or -1 when every bound holds: then x is the minimiser.
Eigen::Index worst_bound(const std::vector<Bound>& state, const Eigen::VectorXd& gradient, double tolerance) {
  Eigen::Index worst = -1;
  double worst_violation = tolerance;
  for (std::size_t i = 0; i < state.size(); ++i) {
    const double gi = gradient(static_cast<Eigen::Index>(i));
    const double violation = state[i] == Bound::Lower ? -gi : state[i] == Bound::Upper ? gi : 0.0;
    if (violation > worst_violation) {
      worst_violation = violation;
      worst = static_cast<Eigen::Index>(i);
    }
  }
  return worst;
}

}  // namespace

BoxQpResult solve_box_qp(const Eigen::MatrixXd& h, const Eigen::VectorXd& g, double lower, double upper,
                         Eigen::VectorXd* x, int max_iterations, double tolerance) {
  FACETRACK_CHECK(x != nullptr && h.rows() == h.cols() && g.size() == h.rows() && x->size() == h.rows());
  FACETRACK_CHECK(lower < upper);
  Eigen::VectorXd& v = *x;
  v = v.cwiseMax(lower).cwiseMin(upper);
  std::vector<Bound> state(static_cast<std::size_t>(v.size()));
  for (Eigen::Index i = 0; i < v.size(); ++i)
    state[static_cast<std::size_t>(i)] = v(i) <= lower ? Bound::Lower : v(i) >= upper ? Bound::Upper : Bound::Free;
  const double scaled_tolerance = tolerance * (1.0 + g.cwiseAbs().maxCoeff());

  BoxQpResult result;
  for (; result.iterations < max_iterations; ++result.iterations) {
    const Eigen::VectorXd gradient = h * v + g;
    const std::vector<Eigen::Index> free = free_variables(state);
    const Eigen::VectorXd step = free.empty() ? Eigen::VectorXd() : newton_step(h, gradient, free);
    // The longest part of the step that stays in the box, and the variable that stops it.
    double alpha = 1.0;
    Eigen::Index blocking = -1;
    for (std::size_t k = 0; k < free.size(); ++k) {
      const double vi = v(free[k]), di = step(static_cast<Eigen::Index>(k));
      const double room = di < 0 ? (lower - vi) / di : di > 0 ? (upper - vi) / di : 1.0;
      if (room < alpha) {
        alpha = std::max(0.0, room);
        blocking = static_cast<Eigen::Index>(k);
      }
    }
    for (std::size_t k = 0; k < free.size(); ++k) v(free[k]) += alpha * step(static_cast<Eigen::Index>(k));
    if (blocking >= 0) {  // a new bound: hold that variable there
      const Eigen::Index i = free[static_cast<std::size_t>(blocking)];
      const bool at_lower = step(blocking) < 0;
      v(i) = at_lower ? lower : upper;
      state[static_cast<std::size_t>(i)] = at_lower ? Bound::Lower : Bound::Upper;
      continue;
    }
    // At the minimiser over the free variables: release the bound that holds x back most.
    const Eigen::Index release = worst_bound(state, h * v + g, scaled_tolerance);
    if (release < 0) {
      result.converged = true;
      return result;
    }
    state[static_cast<std::size_t>(release)] = Bound::Free;
  }
  return result;
}

}  // namespace facetrack
