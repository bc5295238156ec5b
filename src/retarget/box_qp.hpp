#pragma once
// Convex quadratic programs over a box: min 0.5 x^T H x + g^T x subject to lower <= x_i <= upper,
// with H symmetric positive definite. The retargeter's coefficient step is one (with the pose
// fixed, the reprojection and every prior term are quadratic in the coefficients, and the
// coefficients are bounded): solved exactly by a primal active-set method, in a few Cholesky
// factorisations of at most 42 x 42, where a general bounded Levenberg-Marquardt spends most of
// its time in its projected line search.

#include <Eigen/Core>

namespace facetrack {

struct BoxQpResult {
  int iterations = 0;      // active-set changes made
  bool converged = false;  // the KKT conditions hold (to the tolerance) at the returned x
};

// Starts from *x (clamped into the box) and leaves the minimiser there. At most max_iterations
// changes of the active set; `tolerance` is the gradient size below which a bound's multiplier
// counts as 0. Throws nothing; a non-positive-definite H is a programmer error (FACETRACK_CHECK).
BoxQpResult solve_box_qp(const Eigen::MatrixXd& h, const Eigen::VectorXd& g, double lower, double upper,
                         Eigen::VectorXd* x, int max_iterations = 200, double tolerance = 1e-10);

}  // namespace facetrack
