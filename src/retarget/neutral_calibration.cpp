#include "facetrack/retarget/neutral_calibration.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <optional>

#include "facetrack/core/error.hpp"
#include "facetrack/core/landmarks.hpp"

namespace facetrack {

void NeutralCalibrationOptions::validate() const {
  if (rounds < 0) throw Error("neutral calibration: rounds must be >= 0");
  if (!(rest_quantile >= 0 && rest_quantile <= 1)) throw Error("neutral calibration: rest_quantile must be in [0, 1]");
  if (!(lower_bound <= 0)) throw Error("neutral calibration: lower_bound must be <= 0");
  if (!(neutral_share > 0 && neutral_share <= 1)) throw Error("neutral calibration: neutral_share must be in (0, 1]");
  if (!(prior_frames > 0)) throw Error("neutral calibration: prior_frames must be positive");
  if (!(robust_threshold > 0)) throw Error("neutral calibration: robust_threshold must be positive");
  if (max_frames < 1) throw Error("neutral calibration: max_frames must be at least 1");
  if (fit_alternations < 0 || fit_joint_iterations < 0 || (fit_alternations == 0 && fit_joint_iterations == 0))
    throw Error("neutral calibration: fit_alternations and fit_joint_iterations must be >= 0, not both 0");
}

namespace {

constexpr int kIrlsIterations = 3;

double quantile(std::vector<double> values, double q) {
  const auto k = static_cast<std::size_t>(std::lround(q * static_cast<double>(values.size() - 1)));
  std::nth_element(values.begin(), values.begin() + static_cast<long>(k), values.end());
  return values[k];
}

// Each key shape's rest level over the frames: a quantile of its coefficients.
Eigen::VectorXd rest_levels(const std::vector<CalibrationFrame>& frames, int shapes, double rest_quantile) {
  Eigen::VectorXd rest(shapes);
  std::vector<double> values(frames.size());
  for (int j = 0; j < shapes; ++j) {
    for (std::size_t i = 0; i < frames.size(); ++i) values[i] = frames[i].coefficients(j);
    rest(j) = quantile(values, rest_quantile);
  }
  return rest;
}

// One landmark's correction from what the frames' fits left unexplained there: the 3D offset d
// with A_i d ~ r_i for every frame i (A_i its projection), found by iteratively reweighted
// least squares with Huber weights, and pulled towards 0 with weight `prior`.
Eigen::Vector3d robust_offset(const std::vector<Eigen::Matrix<double, 2, 3>>& a, const std::vector<Eigen::Vector2d>& r,
                              const std::vector<double>& threshold, double prior) {
  std::vector<double> weight(a.size(), 1.0);
  Eigen::Vector3d d = Eigen::Vector3d::Zero();
  for (int it = 0; it < kIrlsIterations; ++it) {
    Eigen::Matrix3d normal = prior * Eigen::Matrix3d::Identity();
    Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < a.size(); ++i) {
      normal.noalias() += weight[i] * a[i].transpose() * a[i];
      rhs.noalias() += weight[i] * a[i].transpose() * r[i];
    }
    d = normal.ldlt().solve(rhs);
    for (std::size_t i = 0; i < a.size(); ++i) {
      const double e = (a[i] * d - r[i]).norm();
      weight[i] = e <= threshold[i] ? 1.0 : threshold[i] / e;
    }
  }
  return d;
}

// Step 3: the per-landmark correction of K0 from the frames' residuals; also their RMS as a
// fraction of the inter-ocular distance.
Points3D residual_offsets(const std::vector<CalibrationFrame>& frames, const KeyShapes& keys,
                          const NeutralCalibrationOptions& options, double* rms) {
  const Eigen::Index points = keys.neutral.rows();
  std::vector<Shape2D> residuals;
  std::vector<double> threshold;
  double mean_scale_squared = 0, squared = 0;
  for (const auto& f : frames) {
    residuals.push_back(f.shape - f.pose.project(keys.evaluate(f.coefficients)));
    const double iod = ibug68::inter_ocular_distance(f.shape);
    threshold.push_back(options.robust_threshold * iod);
    mean_scale_squared += f.pose.scale * f.pose.scale / static_cast<double>(frames.size());
    squared += residuals.back().rowwise().squaredNorm().mean() / (iod * iod);
  }
  *rms = std::sqrt(squared / static_cast<double>(frames.size()));
  const double prior = options.prior_frames * mean_scale_squared;
  Points3D offsets(points, 3);
  std::vector<Eigen::Matrix<double, 2, 3>> a(frames.size());
  std::vector<Eigen::Vector2d> r(frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i)
    a[i] = frames[i].pose.scale * frames[i].pose.model_rotation().topRows<2>();
  for (Eigen::Index p = 0; p < points; ++p) {
    for (std::size_t i = 0; i < frames.size(); ++i) r[i] = residuals[i].row(p).transpose();
    offsets.row(p) = robust_offset(a, r, threshold, prior).transpose();
  }
  return offsets;
}

// Step 3b, for step 4 alone: each coefficient less its linear trend in the head's turn over the
// frames. Over the least expressive frames no shape should rise and fall as the head turns; when
// one does, its key shape stands in for an error of K0's depth (a chin placed too far forward
// climbs on the image as the head tips back, and a jaw opening explains that). Without the trend in
// the coefficients its landmark motion stays in the frames' residuals, where step 4 turns it into
// K0's 3D offsets as each frame's pose sees them. The turn is the rotated model axis towards the
// camera (its x and y: yaw and pitch to first order); the ridge keeps a window of frames that
// hardly turn (a spread under a degree or so) from fitting a trend to noise.
void remove_turn_trends(std::vector<CalibrationFrame>& frames) {
  constexpr double kTurnSpread = 0.02;  // radians: about a degree
  constexpr double kMinTrendShare = 0.35;
  const auto n = static_cast<Eigen::Index>(frames.size());
  if (n < 3) return;
  Eigen::MatrixXd turn(n, 2);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Matrix3d r = frames[static_cast<std::size_t>(i)].pose.model_rotation();
    turn.row(i) << r(0, 2), r(1, 2);
  }
  turn.rowwise() -= turn.colwise().mean();
  const Eigen::Index shapes = frames.front().coefficients.size();
  Eigen::MatrixXd coefficients(n, shapes);
  for (Eigen::Index i = 0; i < n; ++i)
    coefficients.row(i) = frames[static_cast<std::size_t>(i)].coefficients.transpose();
  const Eigen::Matrix2d normal =
      turn.transpose() * turn + static_cast<double>(n) * kTurnSpread * kTurnSpread * Eigen::Matrix2d::Identity();
  const Eigen::MatrixXd trend = normal.ldlt().solve(turn.transpose() * coefficients);  // 2 x shapes
  // Only a shape whose coefficient follows the turn closely (the trend holding at least 35% of its
  // variance over the frames) loses its trend: expressions that come with a turn over a few
  // seconds follow it by chance, less closely. On bench_retarget's sequences, whose K0 depth the
  // identity model gets right, no shape's share went above 0.21; on the turning photo clips of
  // bench_animation_photos.py the largest were 0.8-0.9 (docs/results.md).
  const Eigen::MatrixXd centred = coefficients.rowwise() - coefficients.colwise().mean();
  const Eigen::MatrixXd follows = turn * trend;
  for (Eigen::Index j = 0; j < shapes; ++j) {
    const double share = follows.col(j).squaredNorm() / std::max(1e-12, centred.col(j).squaredNorm());
    if (share >= kMinTrendShare) coefficients.col(j) -= follows.col(j);
  }
  for (Eigen::Index i = 0; i < n; ++i)
    frames[static_cast<std::size_t>(i)].coefficients = coefficients.row(i).transpose();
}

// The least expressive share of the frames: those whose fitted expression moves the landmarks
// least (as a fraction of the inter-ocular distance).
std::vector<CalibrationFrame> least_expressive(const std::vector<CalibrationFrame>& frames, const KeyShapes& keys,
                                               double share) {
  std::vector<std::pair<double, std::size_t>> order;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const CalibrationFrame& f = frames[i];
    Eigen::VectorXd active = f.coefficients.cwiseMax(0.0);
    const Shape2D moved = f.pose.project(keys.evaluate(active)) - f.pose.project(keys.neutral);
    order.emplace_back(std::sqrt(moved.rowwise().squaredNorm().mean()) / ibug68::inter_ocular_distance(f.shape), i);
  }
  std::sort(order.begin(), order.end());
  const auto keep =
      std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(share * static_cast<double>(order.size()))));
  std::vector<CalibrationFrame> out;
  for (std::size_t k = 0; k < keep && k < order.size(); ++k) out.push_back(frames[order[k].second]);
  return out;
}

// At most `count` of the frames, evenly spread over them, in their order.
std::vector<FrameResult> evenly_thinned(const std::vector<FrameResult>& frames, int count) {
  if (frames.size() <= static_cast<std::size_t>(count)) return frames;
  std::vector<FrameResult> out;
  out.reserve(static_cast<std::size_t>(count));
  for (int k = 0; k < count; ++k)
    out.push_back(frames[static_cast<std::size_t>(k) * frames.size() / static_cast<std::size_t>(count)]);
  return out;
}

}  // namespace

NeutralCalibration update_neutral(const std::vector<CalibrationFrame>& frames, const KeyShapes& keys,
                                  const NeutralCalibrationOptions& options) {
  options.validate();
  if (frames.empty()) throw Error("neutral calibration: no frame to take the neutral face from");
  for (const auto& f : frames)
    if (f.shape.rows() != keys.neutral.rows() || f.coefficients.size() != keys.num_shapes())
      throw Error("neutral calibration: a frame's landmarks or coefficients do not match the key shapes");
  NeutralCalibration result;
  result.candidates = static_cast<int>(frames.size());
  const std::vector<CalibrationFrame> combined = least_expressive(frames, keys, options.neutral_share);
  const Eigen::VectorXd rest = options.rest_levels ? rest_levels(combined, keys.num_shapes(), options.rest_quantile)
                                                   : Eigen::VectorXd::Zero(keys.num_shapes());
  for (const auto& f : combined) result.frames.push_back(f.frame);
  // The rest levels are medians, which a trend centred on the frames hardly moves; the trend is
  // taken out for step 4 only, whose offsets are where it belongs.
  std::vector<CalibrationFrame> detrended = combined;
  if (options.turn_trends) remove_turn_trends(detrended);
  const Points3D offsets = residual_offsets(detrended, keys, options, &result.residual);
  result.neutral = keys.evaluate(rest) + offsets;
  return result;
}

NeutralCalibration calibrate_neutral(const std::vector<FrameResult>& all_candidates, const Avatar& landmark_avatar,
                                     const Points3D& start, const RetargetOptions& retarget_options,
                                     const KeyShapeOptions& key_shape_options,
                                     const NeutralCalibrationOptions& options) {
  options.validate();
  if (all_candidates.empty()) throw Error("neutral calibration: no candidate frame");
  const std::vector<FrameResult> candidates = evenly_thinned(all_candidates, options.max_frames);
  NeutralCalibration result;
  result.neutral = start;
  result.candidates = static_cast<int>(candidates.size());
  RetargetOptions fit_options = retarget_options;
  fit_options.coefficient_lower_bound = options.lower_bound;
  // The rest levels need coefficients free of the animation's biases towards 0.
  fit_options.sparsity_weight = 0.0;
  fit_options.antagonist_weight = 0.0;
  // Each round's fits start from the last round's, so their solves converge over the rounds.
  fit_options.alternations = options.fit_alternations;
  fit_options.joint_iterations = options.fit_joint_iterations;
  // Each frame's fit of the previous round starts the next (K0 moves little between rounds). In
  // the first round each frame starts from the pose of the candidate before it (a fraction of a
  // second earlier: the head has moved little), which saves the cold start's extra iterations
  // (Retargeter::fit_frame) on all but the first.
  std::vector<std::optional<RetargetResult>> previous(candidates.size());
  for (int round = 0; round < options.rounds; ++round) {
    const Retargeter retargeter(make_key_shapes(landmark_avatar, result.neutral, key_shape_options), fit_options);
    std::vector<CalibrationFrame> retargeted;
    std::optional<WeakPerspectivePose> last_pose;
    for (std::size_t i = 0; i < candidates.size(); ++i) {
      const auto& before = previous[i];
      const RetargetResult r =
          before ? retargeter.fit_frame(candidates[i].shape, {retargeter.solved_coefficients(before->coefficients)},
                                        &before->pose)
                 : retargeter.fit_frame(candidates[i].shape, {}, last_pose ? &*last_pose : nullptr);
      previous[i].reset();
      if (!r.success) continue;
      last_pose = r.pose;
      retargeted.push_back({candidates[i].frame, candidates[i].shape, r.pose, r.coefficients});
      previous[i] = r;
    }
    if (retargeted.empty()) break;  // keep the last K0: nothing to refine it with
    result = update_neutral(retargeted, retargeter.key_shapes(), options);
    result.rounds = round + 1;
  }
  return result;
}

}  // namespace facetrack
