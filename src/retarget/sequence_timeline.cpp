#include "facetrack/retarget/sequence_timeline.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "facetrack/core/error.hpp"

namespace facetrack {

namespace {

std::string number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", value);
  return text;
}

void check_frame_numbers(const std::vector<FrameResult>& frames, const SequenceTimelineOptions& options) {
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const int frame = frames[i].frame;
    if (frame < 0 || frame > options.max_frame_number)
      throw Error("frame number " + std::to_string(frame) + " is outside [0, " +
                  std::to_string(options.max_frame_number) + "]");
    if (i > 0 && frame <= frames[i - 1].frame)
      throw Error("frame " + std::to_string(frame) + " follows frame " + std::to_string(frames[i - 1].frame) +
                  ": frame numbers must increase (a duplicated or reordered row)");
  }
}

// Why the rows' timestamps cannot be the animation's times, or "" when they can.
std::string unusable_timestamps(const std::vector<FrameResult>& frames, const SequenceTimelineOptions& options) {
  for (const FrameResult& f : frames)
    if (!(std::abs(f.timestamp) <= options.max_timestamp_seconds))
      return "are out of range: " + number(f.timestamp) + " s at frame " + std::to_string(f.frame) + ", beyond " +
             number(options.max_timestamp_seconds) + " s";
  const bool all_zero =
      std::all_of(frames.begin(), frames.end(), [](const FrameResult& f) { return f.timestamp == 0.0; });
  if (all_zero && frames.size() > 1) return "are absent";
  const FrameResult* previous = nullptr;
  for (const FrameResult& f : frames) {
    if (!f.success) continue;
    if (previous && !(f.timestamp > previous->timestamp))
      return "do not increase: frame " + std::to_string(f.frame) + " at " + number(f.timestamp) + " s follows frame " +
             std::to_string(previous->frame) + " at " + number(previous->timestamp) + " s";
    previous = &f;
  }
  return {};
}

}  // namespace

void SequenceTimelineOptions::validate() const {
  if (!(fps > 0.0 && fps <= 1000.0)) throw Error("sequence timeline: fps must be in (0, 1000]");
  if (!(max_timestamp_seconds > 0.0 && max_timestamp_seconds <= 1e12))
    throw Error("sequence timeline: max_timestamp_seconds must be in (0, 1e12]");
  if (max_frame_number < 0) throw Error("sequence timeline: max_frame_number must be >= 0");
  if (max_missing_frames < 0) throw Error("sequence timeline: max_missing_frames must be >= 0");
}

SequenceTiming choose_frame_times(std::vector<FrameResult>& frames, const SequenceTimelineOptions& options) {
  options.validate();
  check_frame_numbers(frames, options);
  SequenceTiming timing;
  timing.reason = unusable_timestamps(frames, options);
  if (timing.reason.empty()) return timing;
  timing.source = TimestampSource::FrameRate;
  for (FrameResult& f : frames) f.timestamp = f.frame / options.fps;
  return timing;
}

bool has_coefficients(const FrameResult& frame) {
  return frame.success && !frame.coefficients.empty() && std::isfinite(frame.coefficients.front());
}

MorphAnimation keyframe_animation(const std::vector<FrameResult>& frames, const std::vector<std::string>& names) {
  std::vector<const FrameResult*> keyframes;
  for (const FrameResult& f : frames)
    if (has_coefficients(f)) keyframes.push_back(&f);
  if (keyframes.empty()) throw Error("no frame was retargeted; no animation to write");
  MorphAnimation animation;
  animation.names = names;
  animation.weights.resize(static_cast<Eigen::Index>(keyframes.size()), static_cast<Eigen::Index>(names.size()));
  for (std::size_t i = 0; i < keyframes.size(); ++i) {
    const FrameResult& f = *keyframes[i];
    if (f.coefficients.size() != names.size())
      throw Error("frame " + std::to_string(f.frame) + " has " + std::to_string(f.coefficients.size()) +
                  " coefficients for " + std::to_string(names.size()) + " blendshapes");
    animation.times.push_back(f.timestamp);
    for (std::size_t j = 0; j < names.size(); ++j)
      animation.weights(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = f.coefficients[j];
  }
  return animation;
}

int drawn_frame_count(const std::vector<FrameResult>& frames, const SequenceTimelineOptions& options) {
  options.validate();
  if (frames.empty()) return 0;
  check_frame_numbers(frames, options);
  // The largest jump, for the message: from the start (frame 0) or between two rows.
  int jump_from = -1, jump_to = frames.front().frame;
  for (std::size_t i = 1; i < frames.size(); ++i)
    if (frames[i].frame - frames[i - 1].frame > jump_to - jump_from) {
      jump_from = frames[i - 1].frame;
      jump_to = frames[i].frame;
    }
  const long long count = static_cast<long long>(frames.back().frame) + 1;
  const long long missing = count - static_cast<long long>(frames.size());
  if (missing > options.max_missing_frames)
    throw Error("the frame numbers leave " + std::to_string(missing) + " frames without a row (" +
                (jump_from < 0 ? "the first row is frame " + std::to_string(jump_to)
                               : "frame " + std::to_string(jump_to) + " follows frame " + std::to_string(jump_from)) +
                "), more than the " + std::to_string(options.max_missing_frames) +
                " a video drawn from the rows may have");
  return static_cast<int>(count);
}

}  // namespace facetrack
