#include "facetrack/retarget/sequence_retargeter.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numeric>

#include "facetrack/core/error.hpp"

namespace facetrack {

void SequenceRetargetOptions::validate() const {
  retarget.validate();
  neutral.validate();
  calibration.validate();
  if (neutral_frame < -1) throw Error("sequence retarget options: neutral_frame must be >= 0, or -1 for automatic");
  if (!(refine_seconds > 0)) throw Error("sequence retarget options: refine_seconds must be positive");
  if (!(live_window_seconds > 0)) throw Error("sequence retarget options: live_window_seconds must be positive");
  key_shapes.validate();
  if (!(max_model_distance >= 0)) throw Error("sequence retarget options: max_model_distance must be >= 0");
  smoothing.validate();
  LandmarkSmoothingOptions live = smoothing;
  live.radius = live_smoothing_radius;
  live.validate();
}

namespace {

constexpr double kDegrees = 57.29577951308232;
// A live refinement waits for at least this many candidate frames.
constexpr std::size_t kMinimumCalibrationFrames = 5;

// The avatar as far as the key shapes need it: its landmark vertices and their blendshape
// displacements (a full head mesh with 51 shapes is tens of megabytes; this is a few hundred kB).
Avatar reduce_to_landmarks(const Avatar& avatar) {
  std::vector<Points3D> deltas;
  for (int j = 0; j < avatar.num_blendshapes(); ++j) deltas.push_back(avatar.landmark_delta(j));
  std::vector<int> identity(68);
  std::iota(identity.begin(), identity.end(), 0);
  return Avatar(avatar.landmark_neutral(), deltas, avatar.names(), {}, identity, avatar.source());
}

std::string seconds_text(double seconds) {
  char text[32];
  std::snprintf(text, sizeof text, "%g s", seconds);
  return text;
}

std::string calibration_text(const NeutralCalibration& c) {
  char text[200];
  std::snprintf(text, sizeof text,
                "K0 calibrated on %zu confident near-frontal frames in %d rounds (each shape at its rest level; "
                "unexplained residual %.1f%% of the inter-ocular distance)",
                c.frames.size(), c.rounds, 100 * c.residual);
  return text;
}

// The frame as the solve sees it: its landmarks smoothed.
FrameResult solved_view(const SmoothedFrame& f) {
  FrameResult out = f.frame;
  if (out.success) out.shape = f.smoothed;
  return out;
}

std::vector<FrameResult> solved_views(const std::vector<SmoothedFrame>& frames) {
  std::vector<FrameResult> out;
  out.reserve(frames.size());
  for (const auto& f : frames) out.push_back(solved_view(f));
  return out;
}

std::string key_shape_text(ExpressionTransfer expressions, const ModelDistance& distance) {
  char text[200];
  std::snprintf(text, sizeof text,
                "; key shapes by %s (the avatar's landmarks are %.1f%% of their inter-ocular distance from the 3D "
                "landmark model's faces, at %.2f times its size)",
                expressions == ExpressionTransfer::Displacement ? "the avatar's displacements" : "deformation transfer",
                100 * distance.residual, 1 / distance.scale);
  return text;
}

LandmarkSmoothingOptions smoothing_for_mode(const SequenceRetargetOptions& options) {
  LandmarkSmoothingOptions smoothing = options.smoothing;
  if (options.mode == CalibrationMode::Live) smoothing.radius = options.live_smoothing_radius;
  return smoothing;
}

}  // namespace

KeyShapeOptions key_shape_options_for(const SequenceRetargetOptions& options, const Avatar& avatar,
                                      const LandmarkModel3D& landmark_model, ModelDistance* distance) {
  KeyShapeOptions out = options.key_shapes;
  if (!options.choose_expression_transfer) return out;
  const ModelDistance d = distance_from_model(landmark_model, avatar.landmark_neutral());
  const bool family = d.residual <= options.max_model_distance && std::abs(std::log(d.scale)) <= std::log(1.1);
  out.expressions = family ? ExpressionTransfer::Displacement : ExpressionTransfer::Deformation;
  if (distance) *distance = d;
  return out;
}

SequenceRetargeter::SequenceRetargeter(const Avatar& avatar, LandmarkModel3D landmark_model, AnimationPrior prior,
                                       SequenceRetargetOptions options)
    : names_(avatar.names()),
      landmark_avatar_(reduce_to_landmarks(avatar)),
      landmark_model_(std::move(landmark_model)),
      prior_(std::move(prior)),
      options_(std::move(options)) {
  if (prior_.empty()) options_.retarget.prior_weight = 0.0;
  options_.validate();
  smoother_ = LandmarkSmoother(smoothing_for_mode(options_));
  if (options_.choose_expression_transfer) {  // the copy made here; the caller's options are not changed
    ModelDistance distance;
    options_.key_shapes = key_shape_options_for(options_, landmark_avatar_, landmark_model_, &distance);
    transfer_report_ = key_shape_text(options_.key_shapes.expressions, distance);
  }
}

SequenceRetargeter::~SequenceRetargeter() {
  if (refinement_.valid()) refinement_.wait();
}

int SequenceRetargeter::num_solved() const {
  return retargeter_ ? static_cast<int>(retargeter_->solved().size()) : 0;
}

bool SequenceRetargeter::window_over(const FrameResult& latest) const {
  if (options_.neutral_frame >= 0 && !retargeter_) return latest.frame >= options_.neutral_frame;
  // Frames are held back only before the first K0 (offline); a live window, or one that
  // recalibrate() opened, refines a K0 in use.
  const double seconds = retargeter_ ? options_.live_window_seconds : options_.neutral.search_seconds;
  return latest.timestamp >= window_start_ + seconds;
}

void SequenceRetargeter::use_neutral(const Points3D& neutral) {
  KeyShapes keys = make_key_shapes(landmark_avatar_, neutral, options_.key_shapes);
  if (retargeter_)
    retargeter_->set_key_shapes(std::move(keys));
  else
    retargeter_ = std::make_unique<Retargeter>(std::move(keys), options_.retarget, prior_);
  ++statistics_.calibrations;
}

// Offline, or with a given neutral frame: K0 from the held frames, before any is retargeted.
void SequenceRetargeter::start_offline() {
  if (options_.neutral_frame >= 0) {
    const auto it = std::find_if(held_.begin(), held_.end(),
                                 [&](const SmoothedFrame& f) { return f.frame.frame == options_.neutral_frame; });
    if (it == held_.end()) throw Error("no frame " + std::to_string(options_.neutral_frame) + " (the neutral frame)");
    if (!it->frame.success)
      throw Error("frame " + std::to_string(options_.neutral_frame) + " (the neutral frame) was not tracked");
    NeutralFrameChoice choice;
    choice.index = static_cast<std::size_t>(it - held_.begin());
    choice.frame = it->frame.frame;
    choice.fit = landmark_model_.fit(it->smoothed, options_.landmark_fit);
    choice.candidates = 1;
    choice.reason = "given";
    neutral_ = std::move(choice);
  } else {
    neutral_ = choose_neutral_frame(solved_views(held_), landmark_model_, options_.neutral, options_.landmark_fit);
  }
  const Shape2D& shape = held_[neutral_->index].smoothed;
  Points3D neutral = options_.neutral_from_image ? lift_to_3d(shape, neutral_->fit.shape, neutral_->fit.pose)
                                                 : neutral_->fit.shape;
  report_ = "neutral frame " + std::to_string(neutral_->frame) + " (" + neutral_->reason + ")";
  if (options_.neutral_frame < 0 && options_.calibration.rounds > 0 && !neutral_->candidate_indices.empty()) {
    std::vector<FrameResult> candidates;
    for (std::size_t i : neutral_->candidate_indices) candidates.push_back(solved_view(held_[i]));
    const NeutralCalibration calibration = calibrate_neutral(candidates, landmark_avatar_, neutral, options_.retarget,
                                                             options_.key_shapes, options_.calibration);
    neutral = calibration.neutral;
    report_ = calibration_text(calibration) + " of the first " + seconds_text(options_.neutral.search_seconds) +
              ", starting from frame " + std::to_string(neutral_->frame);
  }
  use_neutral(neutral);
}

// Live: a provisional K0 from the first tracked frame alone; the window opens there.
void SequenceRetargeter::start_live(const SmoothedFrame& first) {
  NeutralFrameChoice choice;
  choice.frame = first.frame.frame;
  choice.fit = landmark_model_.fit(first.smoothed, options_.landmark_fit);
  choice.candidates = 1;
  choice.reason = "the first tracked frame, provisional";
  neutral_ = std::move(choice);
  use_neutral(options_.neutral_from_image ? lift_to_3d(first.smoothed, neutral_->fit.shape, neutral_->fit.pose)
                                          : neutral_->fit.shape);
  report_ = "provisional K0 from frame " + std::to_string(first.frame.frame) + ", calibrating over " +
            seconds_text(options_.live_window_seconds);
  calibrating_ = true;
  window_start_ = first.frame.timestamp;
  last_refine_ = first.frame.timestamp;
}

void SequenceRetargeter::recalibrate() {
  if (refinement_.valid()) refinement_.wait();
  refinement_ = {};
  calibrating_ = true;
  window_start_ = NAN;  // opens at the next tracked frame
  candidates_.clear();
  candidate_confidences_.clear();
}

void SequenceRetargeter::collect_candidate(const SmoothedFrame& frame, const RetargetResult& result) {
  if (std::isnan(window_start_)) window_start_ = last_refine_ = frame.frame.timestamp;
  const double yaw = std::abs(result.pose.rotation.y()) * kDegrees, pitch = std::abs(result.pose.rotation.x()) * kDegrees;
  if (std::max(yaw, pitch) > options_.neutral.max_rotation_degrees) return;
  candidates_.push_back(solved_view(frame));
  candidate_confidences_.push_back(frame.frame.confidence);
}

// Refines K0 from the window's confident candidates so far (the confidence at least their
// median, as in choose_neutral_frame), in the background or here.
void SequenceRetargeter::refine_live(bool final_refinement) {
  if (refinement_.valid()) return;  // one at a time; the next trigger comes soon
  std::vector<double> sorted = candidate_confidences_;
  if (sorted.size() < kMinimumCalibrationFrames) {
    if (final_refinement) calibrating_ = false;  // too few frames: keep the provisional K0
    return;
  }
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2), sorted.end());
  const double median = sorted[sorted.size() / 2];
  std::vector<FrameResult> confident;
  for (std::size_t i = 0; i < candidates_.size(); ++i)
    if (candidate_confidences_[i] >= median) confident.push_back(candidates_[i]);
  auto work = [confident = std::move(confident), avatar = landmark_avatar_,
               start = retargeter_->key_shapes().neutral, retarget = options_.retarget,
               key_shapes = options_.key_shapes, calibration = options_.calibration] {
    return calibrate_neutral(confident, avatar, start, retarget, key_shapes, calibration);
  };
  refinement_is_final_ = final_refinement;
  if (options_.refine_in_background) {
    refinement_ = std::async(std::launch::async, std::move(work));
  } else {
    apply_refinement(work(), final_refinement);
  }
}

void SequenceRetargeter::apply_refinement(NeutralCalibration calibration, bool final_refinement) {
  use_neutral(calibration.neutral);
  report_ = calibration_text(calibration) + (final_refinement ? " of the calibration window"
                                                              : " so far (still calibrating)");
  if (final_refinement) {
    calibrating_ = false;
    candidates_.clear();
    candidate_confidences_.clear();
  }
}

void SequenceRetargeter::take_finished_refinement() {
  if (!refinement_.valid() || refinement_.wait_for(std::chrono::seconds(0)) != std::future_status::ready) return;
  apply_refinement(refinement_.get(), refinement_is_final_);
}

FrameResult SequenceRetargeter::retarget(SmoothedFrame smoothed) {
  FrameResult& frame = smoothed.frame;
  frame.coefficients.clear();
  if (!frame.success) {
    retargeter_->reset();  // the next face starts without history
    return frame;
  }
  const RetargetResult r = retargeter_->fit(smoothed.smoothed);
  if (r.success) {
    if (calibrating_) collect_candidate(smoothed, r);
    frame.coefficients.assign(r.coefficients.data(), r.coefficients.data() + r.coefficients.size());
    frame.rotation = r.pose.rotation;
    frame.scale = r.pose.scale;
    frame.translation = r.pose.translation;
    const double n = ++statistics_.retargeted;
    statistics_.rms_error += (r.rms_error - statistics_.rms_error) / n;
  } else {
    // Keep the landmarks: the tracker found a face even if the solve failed.
    frame.coefficients.assign(names_.size(), std::nan(""));
    ++statistics_.failed_solves;
  }
  if (calibrating_ && !std::isnan(window_start_)) {
    if (window_over(frame))
      refine_live(true);
    else if (frame.timestamp >= last_refine_ + options_.refine_seconds) {
      last_refine_ = frame.timestamp;
      refine_live(false);
    }
  }
  return frame;
}

std::vector<FrameResult> SequenceRetargeter::release_held() {
  std::vector<FrameResult> out;
  out.reserve(held_.size());
  for (auto& f : held_) out.push_back(retarget(std::move(f)));
  held_.clear();
  return out;
}

std::vector<FrameResult> SequenceRetargeter::push(FrameResult frame) {
  ++statistics_.frames;
  std::vector<FrameResult> out;
  for (SmoothedFrame& ready : smoother_.push(std::move(frame)))
    for (FrameResult& done : process(std::move(ready))) out.push_back(std::move(done));
  return out;
}

// A frame whose smoothing is complete: held back for the calibration, or retargeted.
std::vector<FrameResult> SequenceRetargeter::process(SmoothedFrame frame) {
  take_finished_refinement();
  if (retargeter_) return {retarget(std::move(frame))};
  const bool live = options_.mode == CalibrationMode::Live && options_.neutral_frame < 0;
  if (live) {
    if (!frame.frame.success) return {std::move(frame.frame)};
    start_live(frame);
    return {retarget(std::move(frame))};
  }
  if (held_.empty()) window_start_ = frame.frame.timestamp;
  held_tracked_ = held_tracked_ || frame.frame.success;
  held_.push_back(std::move(frame));
  if (!window_over(held_.back().frame)) return {};
  // Automatic choice needs a tracked frame; keep waiting (choose_neutral_frame widens to the
  // whole sequence at finish()) while none has come.
  if (options_.neutral_frame < 0 && !held_tracked_) return {};
  start_offline();
  return release_held();
}

std::vector<FrameResult> SequenceRetargeter::finish() {
  std::vector<FrameResult> out;
  for (SmoothedFrame& ready : smoother_.finish())
    for (FrameResult& done : process(std::move(ready))) out.push_back(std::move(done));
  if (refinement_.valid()) apply_refinement(refinement_.get(), refinement_is_final_);
  if (held_.empty()) return out;
  if (!retargeter_) {
    if (options_.neutral_frame < 0 && !held_tracked_)
      throw Error("no frame was tracked, so there is no neutral face to retarget from");
    start_offline();
  }
  for (FrameResult& done : release_held()) out.push_back(std::move(done));
  return out;
}

}  // namespace facetrack
