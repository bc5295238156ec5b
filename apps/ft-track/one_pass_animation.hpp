#pragma once
// ft-track --avatar: retargeting in the same pass as the tracking, and everything the animation
// feeds as the frames come back from the SequenceRetargeter (which holds frames back only while
// an offline calibration window lasts): the CSV rows, the side-by-side video (--render), the
// Live Link Face CSV, the glTF keyframes (written at the end) and the VMC bundles, with the
// latency from each frame's capture to its bundle being sent.

#include <chrono>
#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "facetrack/core/tracking_csv.hpp"
#include "facetrack/live/livelink_csv.hpp"
#include "facetrack/live/pacing.hpp"
#include "facetrack/live/vmc.hpp"
#include "facetrack/retarget/avatar.hpp"
#include "facetrack/retarget/sequence_retargeter.hpp"
#include "side_by_side.hpp"
#include "staged_outputs.hpp"
#include "track_modes.hpp"

namespace facetrack::apps {

class OnePassAnimation {
 public:
  // Loads the avatar, the 3D landmark model and the prior; opens the outputs under `staged`'s
  // names (the CSV is the caller's).
  OnePassAnimation(const VideoModeOptions& options, StagedOutputs& staged);
  ~OnePassAnimation();

  const std::vector<std::string>& names() const { return avatar_.names(); }

  // Adds a tracked frame (captured at `captured`); writes and sends what is ready.
  void push(FrameResult row, const cv::Mat& bgr, double fps, std::chrono::steady_clock::time_point captured,
            TrackingCsvWriter& csv);
  // A new neutral-face calibration from the next tracked frame on (the window's c key).
  void recalibrate() { retargeter_.recalibrate(); }
  // The frames still held back, then the files closed (not yet committed) and the summary.
  void finish(TrackingCsvWriter& csv);

 private:
  void write(const std::vector<FrameResult>& ready, TrackingCsvWriter& csv);
  void send_live(const FrameResult& row);

  const VideoModeOptions& options_;
  StagedOutputs& staged_;
  Avatar avatar_;
  SequenceRetargeter retargeter_;
  std::unique_ptr<SideBySideWriter> render_;
  std::map<int, std::vector<unsigned char>> pending_frames_;  // --render: the held frames, JPEG
  // Live outputs.
  LiveFaceState live_;
  std::unique_ptr<VmcSender> vmc_;
  std::unique_ptr<LiveLinkCsvWriter> livelink_;
  std::map<int, std::chrono::steady_clock::time_point> captured_;
  LatencyHistogram latency_;
  std::vector<FrameResult> keyframes_;  // --gltf: the rows' times, coefficients and poses
};

}  // namespace facetrack::apps
