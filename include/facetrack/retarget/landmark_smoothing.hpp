#pragma once
// Zero-phase smoothing of tracked landmarks over time, before they are retargeted, as strong as
// their measured noise asks for.
//
// A tracker's landmarks carry noise of their own in every frame, and the blendshape solve turns
// it into coefficient noise along the directions the 68 landmarks hardly see (eyeWide against
// eyeSquint, the lips' many shapes): the priors that keep those shapes still then also hold
// back the shapes that move. Faces move smoothly at 30 fps, so a weighted average of a frame's
// landmarks with its neighbours' keeps the motion and cuts the noise; but it also blunts a blink
// (5-10 frames), so it is used only as far as the noise needs it:
// - the white noise of the landmarks is measured on the sequence, in reference pixels (a face
//   100 px between the outer eye corners, as the retargeter's weights): each frame's median
//   |second difference| over its 136 coordinates (1.4826 median / sqrt(6) is the standard
//   deviation of white noise; a blink or a talking jaw moves too few points to shift the
//   median), averaged over the last `noise_frames` frames;
// - each frame's landmarks are the Gaussian-weighted mean over the frames within `radius` of it,
//   the Gaussian's sigma (frames) chosen so that the white noise left is `target_noise`: a
//   Gaussian of sigma frames leaves 1 / (2 sqrt(pi) sigma) of the variance, so
//   sigma = (noise / target_noise)^2 / (2 sqrt(pi)), at most radius / 2.
// facetrack's own tracker measures 0.13 reference pixels on the demo video and on the harder
// versions of it (docs/retargeting.md), so its landmarks are left as they are (sigma 0.05
// frames); the synthetic bar cases' 0.5 px at 70 px is 0.71, smoothed with sigma 1.6.
// The weights are symmetric, so the motion is not delayed, but a frame is ready only `radius`
// frames after it arrives (the look-ahead). A window never reaches across a frame without a
// face or a gap in the frame numbers: a lost face may come back elsewhere, or be someone else's.

#include <deque>
#include <vector>

#include "facetrack/core/tracking_csv.hpp"

namespace facetrack {

struct LandmarkSmoothingOptions {
  // Frames on each side that a frame's smoothed landmarks may average; also the look-ahead in
  // frames (0: no smoothing, every frame ready as it arrives).
  int radius = 6;
  // The white landmark noise the smoothing leaves, reference pixels (above).
  double target_noise = 0.3;
  // The noise estimate averages the last this many frames' measurements.
  int noise_frames = 30;

  void validate() const;  // throws Error
};

// A tracked frame as it came, and the landmarks to retarget it by.
struct SmoothedFrame {
  FrameResult frame;  // as pushed (its landmarks unchanged)
  Shape2D smoothed;   // 68 x 2, pixels; empty when the frame has no face
};

// The per-sequence state: the frames waiting for their look-ahead.
class LandmarkSmoother {
 public:
  explicit LandmarkSmoother(LandmarkSmoothingOptions options = {});

  // Adds the next frame (frame numbers increasing). Returns the frames now ready, in order.
  std::vector<SmoothedFrame> push(FrameResult frame);
  // The end of the sequence: every frame still waiting.
  std::vector<SmoothedFrame> finish();

  const LandmarkSmoothingOptions& options() const { return options_; }
  // The white noise of the landmarks measured so far, reference pixels (0 before the third
  // frame of a run), and the Gaussian's sigma it gives, frames.
  double noise() const { return noise_; }
  double sigma() const;

 private:
  // The frame at `index` of pending_, smoothed over its run's neighbours there.
  SmoothedFrame smooth(std::size_t index) const;
  bool ready(std::size_t index) const;
  void measure_noise();

  LandmarkSmoothingOptions options_;
  double noise_ = 0.0;
  int noise_samples_ = 0;
  // The last `radius` frames already released (the past of the next ones) and those not yet.
  std::deque<FrameResult> pending_;
  std::size_t released_ = 0;  // how many of pending_'s front frames were released
};

}  // namespace facetrack
