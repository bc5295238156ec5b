#include "facetrack/retarget/retargeter.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <utility>

#include "facetrack/core/check.hpp"
#include "facetrack/core/error.hpp"
#include "facetrack/core/landmarks.hpp"
#include "facetrack/retarget/landmark_model_3d.hpp"
#include "retarget/box_qp.hpp"
#include "retarget/cost_functions.hpp"

namespace facetrack {

namespace {

constexpr int kPoints = ibug68::kNumPoints;
constexpr int kResiduals = 2 * kPoints;
// A frame's fit leaves about this share of the landmark noise's variance in its residuals: the
// pose and the active shapes absorb the rest. Turns the residuals into a noise estimate.
constexpr double kResidualShare = 0.65;
// The weight of the reference noise in the running noise estimate, in frames (update_noise).
constexpr int kNoisePriorFrames = 5;
// Added to the diagonal of the prior terms' quadratic so that it always has a Cholesky factor,
// even with neither a ridge nor a prior (sparsity alone is linear).
constexpr double kQuadraticFloor = 1e-9;

bool starts_with(const std::string& name, const std::string& prefix) {
  return !prefix.empty() && name.rfind(prefix, 0) == 0;
}

bool is_excluded(const std::string& name, const std::vector<std::string>& prefixes) {
  return std::any_of(prefixes.begin(), prefixes.end(), [&](const std::string& p) { return starts_with(name, p); });
}

// "Left", "Right" or "" for an unsided name.
std::string side_of(const std::string& name) {
  for (const char* side : {"Left", "Right"}) {
    const std::string s = side;
    if (name.size() > s.size() && name.compare(name.size() - s.size(), s.size(), s) == 0) return s;
  }
  return {};
}

// The solved shapes in the order the prior fixes (or the key shapes' own when there is none).
std::vector<int> solved_shapes(const KeyShapes& keys, const RetargetOptions& options, const AnimationPrior& prior) {
  std::vector<int> wanted;
  for (int j = 0; j < keys.num_shapes(); ++j)
    if (!is_excluded(keys.names[static_cast<std::size_t>(j)], options.excluded_prefixes)) wanted.push_back(j);
  if (wanted.empty()) throw Error("retarget: every blendshape is excluded from the solve");
  if (prior.empty()) return wanted;
  std::vector<int> solved;
  for (const auto& name : prior.names()) {
    const auto it = std::find_if(wanted.begin(), wanted.end(),
                                 [&](int j) { return keys.names[static_cast<std::size_t>(j)] == name; });
    if (it == wanted.end())
      throw Error("retarget: the animation prior models '" + name +
                  "', which is not a solved blendshape of this avatar (excluded or missing)");
    solved.push_back(*it);
  }
  if (solved.size() != wanted.size()) {
    std::string missing;
    for (int j : wanted)
      if (std::find(solved.begin(), solved.end(), j) == solved.end())
        missing += (missing.empty() ? "" : ", ") + keys.names[static_cast<std::size_t>(j)];
    throw Error("retarget: the animation prior does not model the solved blendshape(s) " + missing);
  }
  return solved;
}

std::vector<std::pair<int, int>> antagonist_pairs_of(const KeyShapes& keys, const std::vector<int>& solved,
                                                     const RetargetOptions& options) {
  std::vector<std::pair<int, int>> pairs;
  for (const auto& [first, second] : options.antagonists)
    for (std::size_t a = 0; a < solved.size(); ++a)
      for (std::size_t b = 0; b < solved.size(); ++b) {
        const std::string& na = keys.names[static_cast<std::size_t>(solved[a])];
        const std::string& nb = keys.names[static_cast<std::size_t>(solved[b])];
        if (a == b || !starts_with(na, first) || !starts_with(nb, second)) continue;
        // Sided shapes oppose their own side's ("eyeWideLeft" and "eyeSquintLeft"), unless the
        // pair is itself one of sides ("jawLeft" and "jawRight").
        const std::string sa = side_of(na), sb = side_of(nb);
        const bool pair_of_sides = !side_of(first).empty() || !side_of(second).empty();
        if (!pair_of_sides && !sa.empty() && !sb.empty() && sa != sb) continue;
        const std::pair<int, int> pair(static_cast<int>(std::min(a, b)), static_cast<int>(std::max(a, b)));
        if (std::find(pairs.begin(), pairs.end(), pair) == pairs.end()) pairs.push_back(pair);
      }
  return pairs;
}

// What a frame's solve reads: the retargeter's model and the frame's inputs.
struct SolveInputs {
  const KeyShapes& keys;
  const RetargetOptions& options;
  const AnimationPrior& prior;
  const Eigen::MatrixXd& basis;
  const Eigen::VectorXd& weights;
  const std::vector<std::pair<int, int>>& antagonists;
  double key_iod;
  const Shape2D& landmarks;
  std::vector<Eigen::VectorXd> history;  // the part of the previous coefficients the prior uses
  double prior_scale;                    // (noise / reference_noise)^2
};

// One frame's solve: the pose and coefficients it works on and the steps that improve them.
class FrameSolve {
 public:
  FrameSolve(const SolveInputs& in, Eigen::VectorXd start, const WeakPerspectivePose* initial)
      : in_(in), b_(std::move(start)), sqrt_w_(in.weights.cwiseSqrt()), targets_(as_vector(in.landmarks)) {
    update_shape();
    pose_ = initial && initial->scale > 0 ? *initial : initial_pose(shape_, in_.landmarks, in_.weights);
    if (!(pose_.scale > 0)) pose_ = initial_pose(shape_, in_.landmarks, in_.weights);
    base_options_.logging_type = ceres::SILENT;
    base_options_.num_threads = 1;
  }

  // (a) the pose by Levenberg-Marquardt with the coefficients fixed.
  bool pose_step() {
    update_normaliser();
    pose_to_parameters();
    ceres::Problem problem;
    problem.AddResidualBlock(
        costs::PoseReprojection::create(shape_.data(), targets_.data(), sqrt_w_.data(), kPoints, normaliser_), nullptr,
        euler_, scale_translation_);
    ceres::Solver::Options options = base_options_;
    options.linear_solver_type = ceres::DENSE_QR;
    options.max_num_iterations = in_.options.pose_iterations;
    ceres::Solve(options, &problem, &summary_);
    parameters_to_pose();
    if (!summary_.IsSolutionUsable()) return fail("pose step failed: " + summary_.message);
    if (!(pose_.scale > 0)) return fail("pose step failed: the scale became non-positive");
    update_normaliser();
    return true;
  }

  // (b) the coefficients with the pose fixed: the reprojection is linear in b, so the data and
  // prior terms make one convex quadratic in b, minimised exactly over the coefficients' box.
  bool coefficient_step() {
    Eigen::MatrixXd jacobian;
    Eigen::VectorXd offset;
    linearised_reprojection(&jacobian, &offset);
    append_prior_rows(&jacobian, &offset);
    // 0.5 |J b + r0|^2 = 0.5 b^T (J^T J) b + (J^T r0)^T b + const.
    const Eigen::MatrixXd hessian = jacobian.transpose() * jacobian;
    const Eigen::VectorXd linear = jacobian.transpose() * offset;
    const BoxQpResult qp = solve_box_qp(hessian, linear, in_.options.coefficient_lower_bound, 1.0, &b_);
    if (!qp.converged)
      return fail("coefficient step failed: no minimiser after " + std::to_string(qp.iterations) +
                  " active-set changes");
    update_shape();
    return true;
  }

  // Pose and coefficients together (bounded Levenberg-Marquardt): alternation crawls along the
  // valleys where pose and expression trade off (pitch against jawOpen, yaw against jawLeft).
  bool joint_step(int iterations) {
    pose_to_parameters();
    ceres::Problem problem;
    problem.AddResidualBlock(new costs::JointReprojection(in_.keys.neutral.data(), &in_.basis, targets_.data(),
                                                          sqrt_w_.data(), kPoints, normaliser_),
                             nullptr, euler_, scale_translation_, b_.data());
    if (auto quadratic = prior_quadratic())
      problem.AddResidualBlock(new costs::LinearResidual(std::move(quadratic->first), std::move(quadratic->second)),
                               nullptr, b_.data());
    bound_coefficients(&problem);
    // The normal equations of this small, tall system solve faster than its QR, to the same result.
    ceres::Solve(coefficient_options(iterations), &problem, &summary_);
    if (!summary_.IsSolutionUsable() || !(scale_translation_[0] > 0))
      return fail("joint step failed: " + summary_.message);
    parameters_to_pose();
    update_shape();
    return true;
  }

  const Eigen::VectorXd& coefficients() const { return b_; }
  const WeakPerspectivePose& pose() const { return pose_; }
  const Points3D& shape() const { return shape_; }
  const std::string& message() const { return message_.empty() ? summary_.message : message_; }

 private:
  bool fail(std::string why) {
    message_ = std::move(why);
    return false;
  }

  void update_shape() {
    shape_ = in_.keys.neutral;
    Eigen::Map<Eigen::VectorXd>(shape_.data(), 3 * kPoints).noalias() += in_.basis * b_;
  }

  // Residuals in pixels of a reference-sized face: the normaliser follows the pose's scale.
  void update_normaliser() { normaliser_ = in_.options.reference_inter_ocular / (std::abs(pose_.scale) * in_.key_iod); }

  // The pose as Ceres' parameter blocks (Euler angles; scale and translation) and back, the
  // angles brought back to their principal range.
  void pose_to_parameters() {
    for (int k = 0; k < 3; ++k) euler_[k] = pose_.rotation(k);
    scale_translation_[0] = pose_.scale;
    scale_translation_[1] = pose_.translation.x();
    scale_translation_[2] = pose_.translation.y();
  }
  void parameters_to_pose() {
    pose_.rotation = matrix_to_euler(euler_to_matrix(Eigen::Vector3d(euler_[0], euler_[1], euler_[2])));
    pose_.scale = scale_translation_[0];
    pose_.translation = Eigen::Vector2d(scale_translation_[1], scale_translation_[2]);
  }

  // With the pose fixed, residual_i = sqrt(w_i) c (sigma P_i (K0 + K b) + T - s_i) = J b + r0.
  void linearised_reprojection(Eigen::MatrixXd* jacobian, Eigen::VectorXd* offset) const {
    const Eigen::Matrix<double, 2, 3> rows = pose_.scale * pose_.model_rotation().topRows<2>();
    jacobian->resize(kResiduals, b_.size());
    offset->resize(kResiduals);
    for (int i = 0; i < kPoints; ++i) {
      const double w = sqrt_w_(i) * normaliser_;
      jacobian->middleRows(2 * i, 2).noalias() = w * rows * in_.basis.middleRows(3 * i, 3);
      offset->segment<2>(2 * i) =
          w * (rows * in_.keys.neutral.row(i).transpose() + pose_.translation - in_.landmarks.row(i).transpose());
    }
  }

  void append_prior_rows(Eigen::MatrixXd* jacobian, Eigen::VectorXd* offset) const {
    const auto quadratic = prior_quadratic();
    if (!quadratic) return;
    const Eigen::Index rows = jacobian->rows(), m = b_.size();
    jacobian->conservativeResize(rows + m, Eigen::NoChange);
    offset->conservativeResize(rows + m);
    jacobian->bottomRows(m) = quadratic->first;
    offset->tail(m) = quadratic->second;
  }

  // Every term on b but the reprojection, as one residual block r = L b + l whose half squared
  // norm equals, up to a constant, half of: the ridge, the sparsity term, the antagonist products'
  // tangent at the current b, and the mixture prior's majoriser at the current b, all scaled by
  // the noise. None when there is no such term.
  std::optional<std::pair<Eigen::MatrixXd, Eigen::VectorXd>> prior_quadratic() const {
    const RetargetOptions& o = in_.options;
    const bool with_prior = !in_.prior.empty() && o.prior_weight > 0;
    const bool with_antagonists = o.antagonist_weight > 0 && !in_.antagonists.empty();
    if (!with_prior && !(o.coefficient_weight > 0) && !(o.sparsity_weight > 0) && !with_antagonists)
      return std::nullopt;
    const Eigen::Index m = b_.size();
    // 0.5 b^T A b - b^T g: A the Hessian, g the negative linear part.
    Eigen::MatrixXd a = (o.coefficient_weight + kQuadraticFloor) * Eigen::MatrixXd::Identity(m, m);
    Eigen::VectorXd g = Eigen::VectorXd::Constant(m, -0.5 * o.sparsity_weight);
    if (with_antagonists)
      for (const auto& [i, j] : in_.antagonists) {
        g(i) -= 0.5 * o.antagonist_weight * b_(j);
        g(j) -= 0.5 * o.antagonist_weight * b_(i);
      }
    if (with_prior) {
      const AnimationPrior::Quadratic q = in_.prior.majorizer(b_, in_.history);
      a.noalias() += 0.5 * o.prior_weight * q.hessian;
      g.noalias() += 0.5 * o.prior_weight * (q.hessian * q.centre);
    }
    a *= in_.prior_scale;
    g *= in_.prior_scale;
    // 0.5 |L b - L A^-1 g|^2 = 0.5 b^T A b - b^T g + const, with A = L^T L.
    const Eigen::LLT<Eigen::MatrixXd> llt(a);
    FACETRACK_CHECK(llt.info() == Eigen::Success);
    const Eigen::MatrixXd l = llt.matrixU();
    return std::make_pair(l, Eigen::VectorXd(-l * llt.solve(g)));
  }

  void bound_coefficients(ceres::Problem* problem) {
    for (Eigen::Index s = 0; s < b_.size(); ++s) {
      problem->SetParameterLowerBound(b_.data(), static_cast<int>(s), in_.options.coefficient_lower_bound);
      problem->SetParameterUpperBound(b_.data(), static_cast<int>(s), 1.0);
    }
  }

  ceres::Solver::Options coefficient_options(int iterations) const {
    ceres::Solver::Options options = base_options_;
    options.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
    options.max_num_iterations = iterations;
    options.function_tolerance = 1e-10;
    options.parameter_tolerance = 1e-10;
    return options;
  }

  const SolveInputs& in_;
  Eigen::VectorXd b_;
  Eigen::VectorXd sqrt_w_;
  Eigen::VectorXd targets_;
  Points3D shape_;
  WeakPerspectivePose pose_;
  double normaliser_ = 1.0;
  double euler_[3] = {0, 0, 0};
  double scale_translation_[3] = {1, 0, 0};
  ceres::Solver::Options base_options_;
  ceres::Solver::Summary summary_;
  std::string message_;
};

}  // namespace

void RetargetOptions::validate() const {
  if (!(prior_weight >= 0)) throw Error("retarget: prior_weight must be >= 0");
  if (!(coefficient_weight >= 0)) throw Error("retarget: coefficient_weight must be >= 0");
  if (!(sparsity_weight >= 0)) throw Error("retarget: sparsity_weight must be >= 0");
  if (!(antagonist_weight >= 0)) throw Error("retarget: antagonist_weight must be >= 0");
  if (!(reference_inter_ocular > 0)) throw Error("retarget: reference_inter_ocular must be positive");
  if (!(reference_noise > 0)) throw Error("retarget: reference_noise must be positive");
  if (!(noise_time_constant >= 1)) throw Error("retarget: noise_time_constant must be at least 1 frame");
  weights.validate();
  if (alternations < 0) throw Error("retarget: alternations must be >= 0");
  if (alternations == 0 && joint_iterations == 0)
    throw Error("retarget: alternations and joint_iterations cannot both be 0");
  if (pose_iterations < 1) throw Error("retarget: pose_iterations must be at least 1");
  if (joint_iterations < 0) throw Error("retarget: joint_iterations must be >= 0");
  if (!(coefficient_lower_bound <= 0 && coefficient_lower_bound >= -1))
    throw Error("retarget: coefficient_lower_bound must be in [-1, 0]");
  for (const auto& [first, second] : antagonists)
    if (first.empty() || second.empty()) throw Error("retarget: an antagonist prefix is empty");
}

Retargeter::Retargeter(KeyShapes keys, RetargetOptions options, AnimationPrior prior)
    : keys_(std::move(keys)), options_(std::move(options)), prior_(std::move(prior)) {
  options_.validate();
  if (!(options_.prior_weight > 0)) prior_ = AnimationPrior();
  solved_ = solved_shapes(keys_, options_, prior_);
  antagonist_pairs_ = antagonist_pairs_of(keys_, solved_, options_);
  weights_ = options_.weights.per_landmark();
  prepare_basis();
}

void Retargeter::prepare_basis() {
  if (keys_.neutral.rows() != kPoints) throw Error("retarget: the key shapes need 68 points");
  if (keys_.names.size() != keys_.deltas.size()) throw Error("retarget: key shape names and shapes differ in number");
  basis_.resize(3 * kPoints, static_cast<Eigen::Index>(solved_.size()));
  for (std::size_t s = 0; s < solved_.size(); ++s) {
    const Points3D& d = keys_.deltas[static_cast<std::size_t>(solved_[s])];
    if (d.rows() != kPoints) throw Error("retarget: a key shape does not have 68 points");
    basis_.col(static_cast<Eigen::Index>(s)) = Eigen::Map<const Eigen::VectorXd>(d.data(), 3 * kPoints);
  }
  key_iod_ = (keys_.neutral.row(36) - keys_.neutral.row(45)).norm();
  if (!(key_iod_ > 0)) throw Error("retarget: K0's outer eye corners coincide");
}

void Retargeter::set_key_shapes(KeyShapes keys) {
  if (keys.names != keys_.names) throw Error("retarget: new key shapes must have the same blendshapes");
  keys_ = std::move(keys);
  prepare_basis();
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

void Retargeter::update_noise(const RetargetResult& result) {
  // The weighted RMS residual in reference pixels, per coordinate, undone of what the fit absorbed.
  const double reference_rms = result.rms_error * options_.reference_inter_ocular / (result.pose.scale * key_iod_);
  double variance = reference_rms * reference_rms / (2.0 * kResidualShare);
  // The estimate starts at the reference noise, counted as kNoisePriorFrames measurements. Taken
  // from the first frame alone it could be 0: the live calibration's provisional K0 is the first
  // frame's own landmarks, which it fits exactly; and with one frame's rise capped, an estimate
  // near 0 stayed near 0 for seconds, the prior terms with it, so that every shape moved with the
  // landmarks' noise (browDown 0.6 on a still neutral face; docs/results.md, "Other people's faces").
  const double current = noise_frames_ > 0 ? noise_ * noise_ : options_.reference_noise * options_.reference_noise;
  variance = std::min(variance, 9.0 * current);  // one bad frame is not the noise
  ++noise_frames_;
  const double rate =
      1.0 / std::min(static_cast<double>(noise_frames_ + kNoisePriorFrames), options_.noise_time_constant);
  noise_ = std::sqrt(current + rate * (variance - current));
}

RetargetResult Retargeter::fit(const Shape2D& landmarks) {
  const double noise = options_.adapt_to_noise && noise_frames_ > 0 ? noise_ : options_.reference_noise;
  RetargetResult result = fit_frame(landmarks, history_, has_pose_ ? &last_pose_ : nullptr, noise);
  if (!result.success) {
    reset();
    return result;
  }
  if (options_.adapt_to_noise) update_noise(result);
  history_.insert(history_.begin(), solved_coefficients(result.coefficients));
  const std::size_t keep = static_cast<std::size_t>(std::max(prior_.empty() ? 1 : prior_.history(), 1));
  if (history_.size() > keep) history_.resize(keep);
  last_pose_ = result.pose;
  has_pose_ = true;
  return result;
}

RetargetResult Retargeter::fit_frame(const Shape2D& landmarks, const std::vector<Eigen::VectorXd>& previous,
                                     const WeakPerspectivePose* initial, double noise) const {
  if (landmarks.rows() != kPoints || !landmarks.allFinite())
    throw Error("retarget: the landmarks must be 68 finite points");
  const auto ms = static_cast<Eigen::Index>(solved_.size());
  for (const auto& p : previous)
    if (p.size() != ms) throw Error("retarget: a previous coefficient vector has the wrong size");
  if (!(noise > 0)) noise = options_.reference_noise;
  const std::size_t used = prior_.empty() ? 0 : std::min<std::size_t>(previous.size(), prior_.history());
  const SolveInputs inputs{keys_,
                           options_,
                           prior_,
                           basis_,
                           weights_,
                           antagonist_pairs_,
                           key_iod_,
                           landmarks,
                           std::vector<Eigen::VectorXd>(previous.begin(), previous.begin() + static_cast<long>(used)),
                           std::pow(noise / options_.reference_noise, 2)};
  // Start from the previous frame's coefficients (the motion between frames is small).
  Eigen::VectorXd start = previous.empty() ? Eigen::VectorXd::Zero(ms) : previous.front();
  FrameSolve solve(inputs, start.cwiseMax(options_.coefficient_lower_bound).cwiseMin(1.0), initial);

  RetargetResult result;
  result.noise = noise;
  // Without a previous pose (the first frame, after a loss) the start is far: work harder.
  const bool cold = initial == nullptr;
  const int alternations = cold ? std::max(3, options_.alternations) : options_.alternations;
  const int joint_iterations = cold ? std::max(4, 4 * options_.joint_iterations) : options_.joint_iterations;
  for (int it = 0; it < alternations; ++it) {
    const Eigen::VectorXd before = solve.coefficients();
    if (!solve.pose_step() || !solve.coefficient_step()) {
      result.message = solve.message();
      return result;
    }
    result.alternations = it + 1;
    if (it > 0 && (solve.coefficients() - before).cwiseAbs().maxCoeff() < 1e-4) break;
  }
  // A last step so that the pose belongs to the final coefficients.
  const bool finished = joint_iterations > 0 ? solve.joint_step(joint_iterations) : solve.pose_step();
  if (!finished) {
    result.message = solve.message();
    return result;
  }

  result.success = true;
  result.message = solve.message();
  result.coefficients = all_coefficients(solve.coefficients());
  result.pose = solve.pose();
  const Shape2D projected = result.pose.project(solve.shape());
  result.rms_error =
      std::sqrt((weights_.asDiagonal() * (projected - landmarks).rowwise().squaredNorm()).sum() / weights_.sum());
  if (!prior_.empty()) result.prior_energy = prior_.negative_log_density(solve.coefficients(), inputs.history);
  return result;
}

}  // namespace facetrack
