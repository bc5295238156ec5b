#include "facetrack/retarget/retargeter.hpp"

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <optional>
#include <utility>

#include "facetrack/core/error.hpp"
#include "facetrack/retarget/landmark_model_3d.hpp"
#include "retarget/cost_functions.hpp"

namespace facetrack {

void RetargetOptions::validate() const {
  if (!(prior_weight >= 0)) throw Error("retarget: prior_weight must be >= 0");
  if (!(coefficient_weight >= 0)) throw Error("retarget: coefficient_weight must be >= 0");
  if (!(reference_inter_ocular > 0)) throw Error("retarget: reference_inter_ocular must be positive");
  if (!(jaw_weight >= 0 && jaw_weight <= 1)) throw Error("retarget: jaw_weight must be in [0, 1]");
  if (alternations < 1) throw Error("retarget: alternations must be at least 1");
  if (pose_iterations < 1 || coefficient_iterations < 1) throw Error("retarget: iteration limits must be at least 1");
  if (joint_iterations < 0) throw Error("retarget: joint_iterations must be >= 0");
}

Retargeter::Retargeter(KeyShapes keys, RetargetOptions options, AnimationPrior prior)
    : keys_(std::move(keys)), options_(std::move(options)), prior_(std::move(prior)) {
  options_.validate();
  if (keys_.neutral.rows() != 68) throw Error("retarget: the key shapes need 68 points");
  if (keys_.names.size() != keys_.deltas.size()) throw Error("retarget: key shape names and shapes differ in number");
  std::vector<int> wanted;
  for (int j = 0; j < keys_.num_shapes(); ++j) {
    const std::string& name = keys_.names[static_cast<std::size_t>(j)];
    const bool excluded = std::any_of(options_.excluded_prefixes.begin(), options_.excluded_prefixes.end(),
                                      [&](const std::string& p) { return !p.empty() && name.rfind(p, 0) == 0; });
    if (!excluded) wanted.push_back(j);
  }
  if (wanted.empty()) throw Error("retarget: every blendshape is excluded from the solve");
  if (!prior_.empty() && options_.prior_weight > 0) {
    // The prior fixes the order; it must cover exactly the solved shapes.
    for (const auto& name : prior_.names()) {
      const auto it = std::find_if(wanted.begin(), wanted.end(),
                                   [&](int j) { return keys_.names[static_cast<std::size_t>(j)] == name; });
      if (it == wanted.end())
        throw Error("retarget: the animation prior models '" + name +
                    "', which is not a solved blendshape of this avatar (excluded or missing)");
      solved_.push_back(*it);
    }
    if (solved_.size() != wanted.size()) {
      std::string missing;
      for (int j : wanted)
        if (std::find(solved_.begin(), solved_.end(), j) == solved_.end())
          missing += (missing.empty() ? "" : ", ") + keys_.names[static_cast<std::size_t>(j)];
      throw Error("retarget: the animation prior does not model the solved blendshape(s) " + missing);
    }
  } else {
    solved_ = wanted;
    prior_ = AnimationPrior();
  }
  basis_.resize(3 * 68, static_cast<Eigen::Index>(solved_.size()));
  for (std::size_t s = 0; s < solved_.size(); ++s) {
    const Points3D& d = keys_.deltas[static_cast<std::size_t>(solved_[s])];
    basis_.col(static_cast<Eigen::Index>(s)) = Eigen::Map<const Eigen::VectorXd>(d.data(), 3 * 68);
  }
  weights_ = landmark_weights(options_.jaw_weight);
  key_iod_ = (keys_.neutral.row(36) - keys_.neutral.row(45)).norm();
  if (!(key_iod_ > 0)) throw Error("retarget: K0's outer eye corners coincide");
}

Eigen::VectorXd Retargeter::solved_coefficients(const Eigen::VectorXd& all) const {
  Eigen::VectorXd out(static_cast<Eigen::Index>(solved_.size()));
  for (std::size_t s = 0; s < solved_.size(); ++s) out(static_cast<Eigen::Index>(s)) = all(solved_[s]);
  return out;
}

Eigen::VectorXd Retargeter::all_coefficients(const Eigen::VectorXd& solved) const {
  Eigen::VectorXd out = Eigen::VectorXd::Zero(keys_.num_shapes());
  for (std::size_t s = 0; s < solved_.size(); ++s) out(solved_[s]) = solved(static_cast<Eigen::Index>(s));
  return out;
}

void Retargeter::reset() {
  history_.clear();
  has_pose_ = false;
}

RetargetResult Retargeter::fit(const Shape2D& landmarks) {
  RetargetResult result = fit_frame(landmarks, history_, has_pose_ ? &last_pose_ : nullptr);
  if (!result.success) {
    reset();
    return result;
  }
  history_.insert(history_.begin(), solved_coefficients(result.coefficients));
  const std::size_t keep = static_cast<std::size_t>(std::max(prior_.empty() ? 1 : prior_.history(), 1));
  if (history_.size() > keep) history_.resize(keep);
  last_pose_ = result.pose;
  has_pose_ = true;
  return result;
}

RetargetResult Retargeter::fit_frame(const Shape2D& landmarks, const std::vector<Eigen::VectorXd>& previous,
                                     const WeakPerspectivePose* initial) const {
  if (landmarks.rows() != 68 || !landmarks.allFinite()) throw Error("retarget: the landmarks must be 68 finite points");
  const auto ms = static_cast<Eigen::Index>(solved_.size());
  for (const auto& p : previous)
    if (p.size() != ms) throw Error("retarget: a previous coefficient vector has the wrong size");

  // Start from the previous frame's coefficients (the motion between frames is small).
  Eigen::VectorXd b = previous.empty() ? Eigen::VectorXd::Zero(ms) : previous.front();
  b = b.cwiseMax(0.0).cwiseMin(1.0);
  auto shape_of = [&](const Eigen::VectorXd& coefficients) {
    Points3D shape = keys_.neutral;
    Eigen::Map<Eigen::VectorXd>(shape.data(), 3 * 68).noalias() += basis_ * coefficients;
    return shape;
  };
  Points3D shape = shape_of(b);
  WeakPerspectivePose pose = initial ? *initial : initial_pose(shape, landmarks, weights_);
  if (!(pose.scale > 0)) pose = initial_pose(shape, landmarks, weights_);

  const Eigen::VectorXd sqrt_w = weights_.cwiseSqrt();
  const Eigen::VectorXd targets = as_vector(landmarks);
  double euler[3], st[3];
  ceres::Solver::Options solver_options;
  solver_options.logging_type = ceres::SILENT;
  solver_options.num_threads = 1;
  solver_options.linear_solver_type = ceres::DENSE_QR;
  ceres::Solver::Options coefficient_options = solver_options;
  coefficient_options.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
  coefficient_options.max_num_iterations = options_.coefficient_iterations;
  coefficient_options.function_tolerance = 1e-10;
  coefficient_options.parameter_tolerance = 1e-10;
  solver_options.max_num_iterations = options_.pose_iterations;
  const std::size_t history = prior_.empty() ? 0 : std::min<std::size_t>(previous.size(), prior_.history());
  const std::vector<Eigen::VectorXd> used(previous.begin(), previous.begin() + static_cast<long>(history));

  // The quadratic terms on b as one residual block r = L (b - c), 0.5 |r|^2 = 0.5 (b - c)^T A (b - c)
  // + const: the prior's majoriser at the current b (weight w1 / 2, so that the cost is half of
  // eq. 21 throughout) plus the ridge lambda |b|^2 / 2, folded together so that the solves get
  // ms extra rows rather than 2 ms. None when there is neither.
  auto quadratic_terms = [&](const Eigen::VectorXd& at, const std::vector<Eigen::VectorXd>& history_used)
      -> std::optional<std::pair<Eigen::MatrixXd, Eigen::VectorXd>> {
    const bool with_prior = !prior_.empty() && options_.prior_weight > 0;
    if (!with_prior && !(options_.coefficient_weight > 0)) return std::nullopt;
    Eigen::MatrixXd a = options_.coefficient_weight * Eigen::MatrixXd::Identity(ms, ms);
    Eigen::VectorXd a_centre = Eigen::VectorXd::Zero(ms);  // A c
    if (with_prior) {
      const AnimationPrior::Quadratic q = prior_.majorizer(at, history_used);
      a.noalias() += 0.5 * options_.prior_weight * q.hessian;
      a_centre.noalias() += 0.5 * options_.prior_weight * (q.hessian * q.centre);
    }
    const Eigen::LLT<Eigen::MatrixXd> llt(a);
    const Eigen::MatrixXd l = llt.matrixU();
    return std::make_pair(l, Eigen::VectorXd(-l * llt.solve(a_centre)));
  };

  RetargetResult result;
  ceres::Solver::Summary summary;
  double normaliser = 1.0;
  // The pose as Ceres' parameter blocks (Euler angles; scale and translation) and back; the
  // angles are brought back to their principal range.
  auto pose_to_parameters = [&] {
    euler[0] = pose.rotation.x();
    euler[1] = pose.rotation.y();
    euler[2] = pose.rotation.z();
    st[0] = pose.scale;
    st[1] = pose.translation.x();
    st[2] = pose.translation.y();
  };
  auto parameters_to_pose = [&] {
    pose.rotation = matrix_to_euler(euler_to_matrix(Eigen::Vector3d(euler[0], euler[1], euler[2])));
    pose.scale = st[0];
    pose.translation = Eigen::Vector2d(st[1], st[2]);
  };
  auto pose_step = [&] {
    pose_to_parameters();
    ceres::Problem problem;
    problem.AddResidualBlock(
        costs::PoseReprojection::create(shape.data(), targets.data(), sqrt_w.data(), 68, normaliser), nullptr, euler,
        st);
    ceres::Solve(solver_options, &problem, &summary);
    parameters_to_pose();
    return summary.IsSolutionUsable();
  };

  // Without a previous pose (the first frame, after a loss) the start is far: work harder.
  const bool cold = initial == nullptr;
  const int alternations = cold ? std::max(3, options_.alternations) : options_.alternations;
  const int joint_iterations = cold ? 4 * options_.joint_iterations : options_.joint_iterations;
  for (int it = 0; it < alternations; ++it) {
    // The normaliser follows the scale: residuals in pixels of a reference-sized face.
    normaliser = options_.reference_inter_ocular / (std::abs(pose.scale) * key_iod_);
    if (!pose_step()) {
      result.message = "pose step failed: " + summary.message;
      return result;
    }
    if (!(pose.scale > 0)) {
      result.message = "pose step failed: the scale became non-positive";
      return result;
    }
    normaliser = options_.reference_inter_ocular / (pose.scale * key_iod_);

    // (b) with the pose fixed, residual_i = sqrt(w_i) c (sigma P_i (K0 + K b) + T - s_i), linear in b.
    const Eigen::Matrix<double, 2, 3> rows = pose.scale * pose.model_rotation().topRows<2>();
    Eigen::MatrixXd jacobian(136, ms);
    Eigen::VectorXd offset(136);
    for (int i = 0; i < 68; ++i) {
      const double w = sqrt_w(i) * normaliser;
      jacobian.middleRows(2 * i, 2).noalias() = w * rows * basis_.middleRows(3 * i, 3);
      offset.segment<2>(2 * i) =
          w * (rows * keys_.neutral.row(i).transpose() + pose.translation - landmarks.row(i).transpose());
    }
    if (const auto quadratic = quadratic_terms(b, used)) {
      jacobian.conservativeResize(136 + ms, Eigen::NoChange);
      offset.conservativeResize(136 + ms);
      jacobian.bottomRows(ms) = quadratic->first;
      offset.tail(ms) = quadratic->second;
    }
    // |J b + r0|^2 = |R b + Q^T r0|^2 + const for J = QR: the same problem with ms residuals
    // instead of 136 + ms, which makes every Ceres iteration cheaper.
    Eigen::HouseholderQR<Eigen::MatrixXd> qr(jacobian);
    const Eigen::MatrixXd r_factor = qr.matrixQR().topRows(ms).triangularView<Eigen::Upper>();
    const Eigen::VectorXd q_offset = (qr.householderQ().transpose() * offset).head(ms);
    ceres::Problem problem;
    problem.AddResidualBlock(new costs::LinearResidual(r_factor, q_offset), nullptr, b.data());
    for (Eigen::Index s = 0; s < ms; ++s) {
      problem.SetParameterLowerBound(b.data(), static_cast<int>(s), 0.0);
      problem.SetParameterUpperBound(b.data(), static_cast<int>(s), 1.0);
    }
    const Eigen::VectorXd before = b;
    ceres::Solve(coefficient_options, &problem, &summary);
    if (!summary.IsSolutionUsable()) {
      result.message = "coefficient step failed: " + summary.message;
      return result;
    }
    shape = shape_of(b);
    result.alternations = it + 1;
    if ((b - before).cwiseAbs().maxCoeff() < 1e-4 && it > 0) break;
  }
  if (joint_iterations > 0) {
    // Alternation crawls along the valleys where pose and expression trade off (pitch against
    // jawOpen, yaw against jawLeft/Right); a joint bounded Levenberg-Marquardt step from where
    // it stopped reaches the minimum (docs/retargeting.md has the figures).
    pose_to_parameters();
    ceres::Problem problem;
    problem.AddResidualBlock(
        new costs::JointReprojection(keys_.neutral.data(), &basis_, targets.data(), sqrt_w.data(), 68, normaliser),
        nullptr, euler, st, b.data());
    if (const auto quadratic = quadratic_terms(b, used))
      problem.AddResidualBlock(new costs::LinearResidual(quadratic->first, quadratic->second), nullptr, b.data());
    for (Eigen::Index s = 0; s < ms; ++s) {
      problem.SetParameterLowerBound(b.data(), static_cast<int>(s), 0.0);
      problem.SetParameterUpperBound(b.data(), static_cast<int>(s), 1.0);
    }
    ceres::Solver::Options joint_options = coefficient_options;
    // The normal equations of this small, tall system (about 180 residuals, 49 unknowns, damped
    // by Levenberg-Marquardt) solve in a third of the time of its QR, with the same result
    // (bench_retarget: MAE 0.0466 both ways, 1.89 -> 1.31 ms per frame).
    joint_options.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
    joint_options.max_num_iterations = joint_iterations;
    ceres::Solve(joint_options, &problem, &summary);
    if (!summary.IsSolutionUsable() || !(st[0] > 0)) {
      result.message = "joint step failed: " + summary.message;
      return result;
    }
    parameters_to_pose();
    shape = shape_of(b);
  } else if (!pose_step()) {
    // A last pose step, so that the pose belongs to the final coefficients.
    result.message = "pose step failed: " + summary.message;
    return result;
  }
  result.success = true;
  result.message = summary.message;
  result.coefficients = all_coefficients(b);
  result.pose = pose;
  const Shape2D projected = pose.project(shape);
  result.rms_error =
      std::sqrt((weights_.asDiagonal() * (projected - landmarks).rowwise().squaredNorm()).sum() / weights_.sum());
  if (!prior_.empty()) result.prior_energy = prior_.negative_log_density(b, used);
  return result;
}

}  // namespace facetrack
