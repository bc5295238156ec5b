#include "frame_source.hpp"

#include <atomic>
#include <charconv>
#include <condition_variable>
#include <mutex>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/videoio.hpp>
#include <thread>

#include "facetrack/core/error.hpp"
#include "facetrack/live/pacing.hpp"
#include "video_files.hpp"

namespace facetrack::apps {

namespace {

using Clock = std::chrono::steady_clock;

// A number is the camera's index; anything else a device path or stream URL.
bool open_camera(cv::VideoCapture& capture, const std::string& camera) {
  int index = 0;
  const auto [end, ec] = std::from_chars(camera.data(), camera.data() + camera.size(), index);
  if (ec == std::errc() && end == camera.data() + camera.size()) return index >= 0 && capture.open(index);
  return capture.open(camera);
}

class FileSource : public FrameSource {
 public:
  FileSource(const VideoModeOptions& options)
      : capture_(open_video_file(options.video)), max_frames_(options.max_frames) {
    fps_ = video_frame_rate(capture_, options.video, "ft-track");  // warns when implausible
    expected_ = std::max(0, static_cast<int>(capture_.get(cv::CAP_PROP_FRAME_COUNT)));
    if (options.realtime) pacer_ = std::make_unique<RealtimePacer>(fps_);
  }

  bool next(CapturedFrame& frame) override {
    for (;; ++index_) {
      if (max_frames_ > 0 && index_ >= max_frames_) return false;
      if (pacer_ && !pacer_->wait(index_)) {
        if (!capture_.grab()) return false;  // read past, never tracked
        continue;
      }
      if (!capture_.read(frame.bgr) || frame.bgr.empty()) return false;
      frame.captured = Clock::now();
      frame.index = index_;
      frame.timestamp = index_ / fps_;
      ++index_;
      return true;
    }
  }
  int dropped() const override { return pacer_ ? pacer_->dropped() : 0; }

 private:
  cv::VideoCapture capture_;
  int max_frames_ = 0;
  int index_ = 0;
  std::unique_ptr<RealtimePacer> pacer_;
};

class CameraSource : public FrameSource {
 public:
  CameraSource(const VideoModeOptions& options) : max_frames_(options.max_frames) {
    if (!open_camera(capture_, options.camera)) throw Error("camera " + options.camera + ": cannot open it");
    capture_.set(cv::CAP_PROP_BUFFERSIZE, 1);  // the driver's own queue, where the backend allows it
    const double fps = capture_.get(cv::CAP_PROP_FPS);
    if (fps > 0) fps_ = fps;
    grabber_ = std::thread([this] { grab(); });
  }
  ~CameraSource() override {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    grabber_.join();
  }

  bool next(CapturedFrame& frame) override {
    std::unique_lock<std::mutex> lock(mutex_);
    if (max_frames_ > 0 && taken_ >= max_frames_) return false;
    ready_.wait(lock, [&] { return fresh_ || ended_; });
    if (!fresh_) return false;
    frame = latest_;
    latest_.bgr = cv::Mat();  // the grabber writes the next picture into a new buffer
    fresh_ = false;
    ++taken_;
    return true;
  }
  int dropped() const override {
    std::lock_guard<std::mutex> lock(mutex_);
    return replaced_;
  }

 private:
  void grab() {
    Clock::time_point first{};
    for (int index = 0;; ++index) {
      cv::Mat bgr;
      const bool ok = capture_.read(bgr) && !bgr.empty();
      const Clock::time_point now = Clock::now();
      std::lock_guard<std::mutex> lock(mutex_);
      if (stop_ || !ok) {
        ended_ = true;
        ready_.notify_all();
        return;
      }
      if (index == 0) first = now;
      if (fresh_) ++replaced_;  // the tracker never saw the one before: it is stale now
      latest_ = {bgr, index, std::chrono::duration<double>(now - first).count(), now};
      fresh_ = true;
      ready_.notify_all();
    }
  }

  cv::VideoCapture capture_;
  int max_frames_ = 0;
  std::thread grabber_;
  mutable std::mutex mutex_;
  std::condition_variable ready_;
  CapturedFrame latest_;
  bool fresh_ = false, ended_ = false, stop_ = false;
  int replaced_ = 0, taken_ = 0;
};

}  // namespace

std::unique_ptr<FrameSource> FrameSource::open(const VideoModeOptions& options) {
  // OpenCV's backends log each one they try; our own error says what went wrong.
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_ERROR);
  if (options.is_camera()) return std::make_unique<CameraSource>(options);
  return std::make_unique<FileSource>(options);
}

}  // namespace facetrack::apps
