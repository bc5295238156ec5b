#include "facetrack/retarget/sequence_retargeter.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "facetrack/core/error.hpp"

namespace facetrack {

void SequenceRetargetOptions::validate() const {
  retarget.validate();
  neutral.validate();
  if (neutral_frame < -1) throw Error("sequence retarget options: neutral_frame must be >= 0, or -1 for automatic");
  transfer.validate();
}

namespace {

// The avatar as far as the key shapes need it: its landmark vertices and their blendshape
// displacements (a full head mesh with 51 shapes is tens of megabytes; this is a few hundred kB).
Avatar reduce_to_landmarks(const Avatar& avatar) {
  std::vector<Points3D> deltas;
  for (int j = 0; j < avatar.num_blendshapes(); ++j) deltas.push_back(avatar.landmark_delta(j));
  std::vector<int> identity(68);
  std::iota(identity.begin(), identity.end(), 0);
  return Avatar(avatar.landmark_neutral(), deltas, avatar.names(), {}, identity, avatar.source());
}

}  // namespace

SequenceRetargeter::SequenceRetargeter(const Avatar& avatar, LandmarkModel3D landmark_model, AnimationPrior prior,
                                       SequenceRetargetOptions options)
    : names_(avatar.names()),
      landmark_avatar_(reduce_to_landmarks(avatar)),
      landmark_model_(std::move(landmark_model)),
      prior_(std::move(prior)),
      options_(std::move(options)) {
  if (prior_.empty()) options_.retarget.prior_weight = 0.0;
  options_.validate();
}

SequenceRetargeter::~SequenceRetargeter() = default;

int SequenceRetargeter::num_solved() const {
  return retargeter_ ? static_cast<int>(retargeter_->solved().size()) : 0;
}

bool SequenceRetargeter::ready_to_choose(const FrameResult& latest) const {
  if (options_.neutral_frame >= 0) return latest.frame >= options_.neutral_frame;
  // Automatic: once the search window has passed (the first held frame opens it).
  return latest.timestamp >= held_.front().timestamp + options_.neutral.search_seconds;
}

void SequenceRetargeter::choose_neutral() {
  if (options_.neutral_frame >= 0) {
    const auto it = std::find_if(held_.begin(), held_.end(),
                                 [&](const FrameResult& f) { return f.frame == options_.neutral_frame; });
    if (it == held_.end()) throw Error("no frame " + std::to_string(options_.neutral_frame) + " (the neutral frame)");
    if (!it->success)
      throw Error("frame " + std::to_string(options_.neutral_frame) + " (the neutral frame) was not tracked");
    NeutralFrameChoice choice;
    choice.index = static_cast<std::size_t>(it - held_.begin());
    choice.frame = it->frame;
    choice.fit = landmark_model_.fit(it->shape, options_.landmark_fit);
    choice.candidates = 1;
    choice.reason = "given";
    neutral_ = std::move(choice);
  } else {
    neutral_ = choose_neutral_frame(held_, landmark_model_, options_.neutral, options_.landmark_fit);
  }
  const FrameResult& frame = held_[neutral_->index];
  const Points3D user_neutral = options_.neutral_from_image
                                    ? lift_to_3d(frame.shape, neutral_->fit.shape, neutral_->fit.pose)
                                    : neutral_->fit.shape;
  const KeyShapes keys = make_key_shapes(landmark_avatar_, user_neutral, options_.transfer);
  retargeter_ = std::make_unique<Retargeter>(keys, options_.retarget, prior_);
}

FrameResult SequenceRetargeter::retarget(FrameResult frame) {
  frame.coefficients.clear();
  if (!frame.success) {
    retargeter_->reset();  // the next face starts without history
    return frame;
  }
  const RetargetResult r = retargeter_->fit(frame.shape);
  if (r.success) {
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
  if (retargeter_) return {retarget(std::move(frame))};
  held_tracked_ = held_tracked_ || frame.success;
  held_.push_back(std::move(frame));
  if (!ready_to_choose(held_.back())) return {};
  // Automatic choice needs a tracked frame; keep waiting (choose_neutral_frame widens to the
  // whole sequence at finish()) while none has come.
  if (options_.neutral_frame < 0 && !held_tracked_) return {};
  choose_neutral();
  return release_held();
}

std::vector<FrameResult> SequenceRetargeter::finish() {
  if (held_.empty()) return {};
  if (!retargeter_) {
    if (options_.neutral_frame < 0 && !held_tracked_)
      throw Error("no frame was tracked, so there is no neutral face to retarget from");
    choose_neutral();
  }
  return release_held();
}

}  // namespace facetrack
