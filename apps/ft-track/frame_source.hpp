#pragma once
// Where ft-track's video frames come from, each with the moment it was captured (for the
// latency of the live output):
// - a video file, read as fast as tracking goes, or (--realtime) paced at its own frame rate,
//   dropping the frames that tracking has fallen behind (RealtimePacer);
// - a camera, read by a thread of its own that keeps only the newest frame, so that the tracker
//   always gets the latest picture and never a queue of stale ones (the frames it replaced
//   unseen are counted as dropped). Its timestamps are the capture times.

#include <chrono>
#include <memory>
#include <opencv2/core.hpp>

#include "track_modes.hpp"

namespace facetrack::apps {

struct CapturedFrame {
  cv::Mat bgr;
  int index = 0;           // the frame's number in the video (or camera stream)
  double timestamp = 0.0;  // seconds from the first frame
  std::chrono::steady_clock::time_point captured;
};

class FrameSource {
 public:
  // Opens --camera or --video (Error naming it when it cannot be opened).
  static std::unique_ptr<FrameSource> open(const VideoModeOptions& options);
  virtual ~FrameSource() = default;

  // The next frame; false at the end (or after --max-frames).
  virtual bool next(CapturedFrame& frame) = 0;
  double fps() const { return fps_; }
  int expected_frames() const { return expected_; }  // 0: unknown
  virtual int dropped() const = 0;

 protected:
  double fps_ = 25.0;
  int expected_ = 0;
};

}  // namespace facetrack::apps
