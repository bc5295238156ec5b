#pragma once
// Private: the small Ceres cost functions of the retargeter (tests check them against numeric
// derivatives, tests/retarget/test_cost_functions.cpp).

#include <ceres/ceres.h>

#include <Eigen/Core>
#include <cmath>
#include <vector>

namespace facetrack::costs {

// The first two rows of R * F, with R = Rx(e0) Ry(e1) Rz(e2) and F = diag(1, -1, -1) (see
// weak_perspective.hpp). Row-major 2 x 3.
template <typename T>
void projection_rows(const T* euler, T rows[6]) {
  using std::cos;
  using std::sin;
  const T ca = cos(euler[0]), sa = sin(euler[0]);
  const T cb = cos(euler[1]), sb = sin(euler[1]);
  const T cc = cos(euler[2]), sc = sin(euler[2]);
  // R = Rx Ry Rz, rows 0 and 1; then the columns 1 and 2 change sign (times F).
  rows[0] = cb * cc;
  rows[1] = cb * sc;  // -(-cb sc)
  rows[2] = -sb;      // -(sb)
  rows[3] = ca * sc + sa * sb * cc;
  rows[4] = -(ca * cc - sa * sb * sc);
  rows[5] = sa * cb;  // -(-sa cb)
}

// Weak-perspective reprojection of fixed 3D points (the current K0 + sum b_j K_j) against the
// tracked 2D landmarks, with the pose free: parameter blocks euler[3] and
// scale_translation[3] = (sigma, tx, ty). Residuals: 2 per point, each multiplied by
// `sqrt_weights[i] * normaliser` (so the cost is sum_i w_i |.|^2 in normalised pixels).
struct PoseReprojection {
  PoseReprojection(const double* points, const double* targets, const double* sqrt_weights, int num_points,
                   double normaliser)
      : points_(points), targets_(targets), sqrt_weights_(sqrt_weights), n_(num_points), normaliser_(normaliser) {}

  template <typename T>
  bool operator()(const T* euler, const T* scale_translation, T* residuals) const {
    T rows[6];
    projection_rows(euler, rows);
    for (int i = 0; i < n_; ++i) {
      const double* p = points_ + 3 * i;
      const double w = sqrt_weights_[i] * normaliser_;
      const T u = scale_translation[0] * (rows[0] * p[0] + rows[1] * p[1] + rows[2] * p[2]) + scale_translation[1];
      const T v = scale_translation[0] * (rows[3] * p[0] + rows[4] * p[1] + rows[5] * p[2]) + scale_translation[2];
      residuals[2 * i] = w * (u - targets_[2 * i]);
      residuals[2 * i + 1] = w * (v - targets_[2 * i + 1]);
    }
    return true;
  }

  static ceres::CostFunction* create(const double* points, const double* targets, const double* sqrt_weights,
                                     int num_points, double normaliser) {
    return new ceres::AutoDiffCostFunction<PoseReprojection, ceres::DYNAMIC, 3, 3>(
        new PoseReprojection(points, targets, sqrt_weights, num_points, normaliser), 2 * num_points);
  }

 private:
  const double* points_;
  const double* targets_;
  const double* sqrt_weights_;
  int n_;
  double normaliser_;
};

// The reprojection of K0 + sum_j b_j K_j with pose and coefficients free together: parameter
// blocks euler[3], scale_translation[3] and b[m]; residuals as PoseReprojection. Analytic
// Jacobians (the b block alone is 136 x m, too wide for cheap automatic differentiation).
class JointReprojection : public ceres::CostFunction {
 public:
  // neutral: 3N (x0 y0 z0 ...); basis: 3N x m; targets: 2N; sqrt_weights: N.
  JointReprojection(const double* neutral, const Eigen::MatrixXd* basis, const double* targets,
                    const double* sqrt_weights, int num_points, double normaliser)
      : neutral_(neutral),
        basis_(basis),
        targets_(targets),
        sqrt_weights_(sqrt_weights),
        n_(num_points),
        normaliser_(normaliser) {
    set_num_residuals(2 * n_);
    mutable_parameter_block_sizes()->push_back(3);
    mutable_parameter_block_sizes()->push_back(3);
    mutable_parameter_block_sizes()->push_back(static_cast<int>(basis_->cols()));
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const double* euler = parameters[0];
    const double* st = parameters[1];
    const Eigen::Map<const Eigen::VectorXd> b(parameters[2], basis_->cols());
    const Eigen::Index m = basis_->cols();
    // The rows and their derivatives with respect to the three angles, by dual numbers.
    using Jet = ceres::Jet<double, 3>;
    Jet e[3] = {Jet(euler[0], 0), Jet(euler[1], 1), Jet(euler[2], 2)};
    Jet rows[6];
    projection_rows(e, rows);
    const Eigen::VectorXd shape = Eigen::Map<const Eigen::VectorXd>(neutral_, 3 * n_) + (*basis_) * b;
    for (int i = 0; i < n_; ++i) {
      const double* p = shape.data() + 3 * i;
      const double w = sqrt_weights_[i] * normaliser_;
      for (int axis = 0; axis < 2; ++axis) {
        const Jet* r = rows + 3 * axis;
        const Jet projected = r[0] * p[0] + r[1] * p[1] + r[2] * p[2];
        const int k = 2 * i + axis;
        residuals[k] = w * (st[0] * projected.a + st[1 + axis] - targets_[k]);
        if (!jacobians) continue;
        if (jacobians[0])
          for (int a = 0; a < 3; ++a) jacobians[0][3 * k + a] = w * st[0] * projected.v[a];
        if (jacobians[1]) {
          jacobians[1][3 * k] = w * projected.a;
          jacobians[1][3 * k + 1] = axis == 0 ? w : 0.0;
          jacobians[1][3 * k + 2] = axis == 1 ? w : 0.0;
        }
        if (jacobians[2]) {
          const double f0 = w * st[0] * r[0].a, f1 = w * st[0] * r[1].a, f2 = w * st[0] * r[2].a;
          Eigen::Map<Eigen::RowVectorXd>(jacobians[2] + m * k, m) =
              f0 * basis_->row(3 * i) + f1 * basis_->row(3 * i + 1) + f2 * basis_->row(3 * i + 2);
        }
      }
    }
    return true;
  }

 private:
  const double* neutral_;
  const Eigen::MatrixXd* basis_;
  const double* targets_;
  const double* sqrt_weights_;
  int n_;
  double normaliser_;
};

// r = J x + r0 for one parameter block x: with the pose fixed, both the reprojection of
// K0 + sum b_j K_j (eq. 20) and the quadratic bound of the prior (animation_prior.hpp) are
// linear in the coefficients b, so one analytic cost serves both.
class LinearResidual : public ceres::CostFunction {
 public:
  LinearResidual(Eigen::MatrixXd jacobian, Eigen::VectorXd offset)
      : jacobian_(std::move(jacobian)), offset_(std::move(offset)) {
    set_num_residuals(static_cast<int>(jacobian_.rows()));
    mutable_parameter_block_sizes()->push_back(static_cast<int>(jacobian_.cols()));
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const Eigen::Map<const Eigen::VectorXd> x(parameters[0], jacobian_.cols());
    Eigen::Map<Eigen::VectorXd>(residuals, jacobian_.rows()) = jacobian_ * x + offset_;
    if (jacobians && jacobians[0]) {
      // Ceres wants row-major Jacobians.
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(jacobians[0], jacobian_.rows(),
                                                                                         jacobian_.cols()) = jacobian_;
    }
    return true;
  }

 private:
  Eigen::MatrixXd jacobian_;
  Eigen::VectorXd offset_;
};

}  // namespace facetrack::costs
