#pragma once
// The time line of a tracked sequence read from a file (ft-retarget): which frame numbers and
// timestamps it may have, which times the animation is given, the glTF keyframes of the
// retargeted frames, and how many frames a video drawn from the rows (no input video) has.
// These are the policies of a tool that reads other tools' CSVs, kept here so that they are
// one thing each and tested without the tool; docs/retargeting.md describes them for users.

#include <string>
#include <vector>

#include "facetrack/core/tracking_csv.hpp"
#include "facetrack/retarget/gltf_animation.hpp"

namespace facetrack {

struct SequenceTimelineOptions {
  // The frame rate of the times frame / fps, used when the timestamps cannot be.
  double fps = 30.0;
  // Timestamps beyond this magnitude (seconds; about 317 years, so Unix times pass) are not
  // times of a video: a double there can no longer tell frames apart reliably.
  double max_timestamp_seconds = 1e10;
  // Frame numbers from 0 to this (a day at 1,000 fps).
  int max_frame_number = 86'400'000;
  // A video drawn from the rows alone has one frame per frame number from 0 to the last row's;
  // at most this many of them may be without a row (10 minutes at 30 fps), so that a CSV
  // whose frame numbers jump is refused rather than drawn as hours of empty frames.
  int max_missing_frames = 18'000;

  void validate() const;  // throws Error
};

enum class TimestampSource {
  File,       // the rows' own timestamps
  FrameRate,  // frame / fps
};

// Which times a sequence's frames are given, and why.
struct SequenceTiming {
  TimestampSource source = TimestampSource::File;
  // Why frame / fps was used ("are absent", "do not increase: frame 7 at 0.2 s follows frame 6
  // at 0.3 s", "are out of range: 1e+17 s at frame 0, beyond 1e+10 s"); empty for File.
  std::string reason;
};

// Checks the frame numbers and chooses the frames' times, before they are retargeted:
// - throws Error (naming the frame) when a frame number is negative, beyond
//   max_frame_number, or not greater than the one before it (a duplicated or reordered row);
// - keeps the timestamps when every one is finite and within max_timestamp_seconds, and they
//   strictly increase over the tracked rows (success); otherwise every row's timestamp becomes
//   frame / fps, and the result says why (timestamps all 0 are "absent": a CSV without them).
// A single row keeps its timestamp.
SequenceTiming choose_frame_times(std::vector<FrameResult>& frames, const SequenceTimelineOptions& options = {});

// One frame of the result that has coefficients: tracked, and with a finite first coefficient
// (a failed solve gives NaN).
bool has_coefficients(const FrameResult& frame);

// The morph-weight keyframes of the retargeted frames that have coefficients, at their
// timestamps (strictly increasing after choose_frame_times), one column per name. Throws Error
// when no frame has coefficients or a frame's coefficient count is not names.size().
MorphAnimation keyframe_animation(const std::vector<FrameResult>& frames, const std::vector<std::string>& names);

// The number of frames of a video drawn from the rows alone (one per frame number from 0 to the
// last row's). Throws Error when more than options.max_missing_frames of them would have no row,
// naming the largest jump in the frame numbers.
int drawn_frame_count(const std::vector<FrameResult>& frames, const SequenceTimelineOptions& options = {});

}  // namespace facetrack
