#pragma once
// The side-by-side video of ft-retarget --render and ft-track --render: on the left the input
// frame with its landmarks, on the right the avatar animated by the frame's coefficients
// (turning with the head, centred and at a fixed size). Written to a temporary name beside the
// output and renamed by close(); destroying it unclosed removes the temporary file.

#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>

#include "facetrack/core/tracking_csv.hpp"
#include "facetrack/retarget/avatar.hpp"
#include "facetrack/retarget/avatar_render.hpp"
#include "video_files.hpp"

namespace facetrack::apps {

class SideBySideWriter {
 public:
  // frame_size: the input frames'; panel_height: each half's height (0: the input's). The
  // avatar must outlive the writer. Throws Error when the file cannot be created.
  SideBySideWriter(std::filesystem::path path, const Avatar& avatar, cv::Size frame_size, double fps,
                   int panel_height = 0, RenderOptions render = {});
  ~SideBySideWriter();
  SideBySideWriter(const SideBySideWriter&) = delete;
  // Throws the constructor's Error for a frame size it cannot write, naming `path`: the user's
  // name, for a writer that is then given a staging name (StagedOutputs).
  static void check_frame_size(const std::filesystem::path& path, cv::Size frame_size, int panel_height = 0);
  SideBySideWriter& operator=(const SideBySideWriter&) = delete;

  // One frame (BGR or grey) and its result (nullptr or unsuccessful: "no face", and the avatar
  // holds its last expression).
  void write(const cv::Mat& frame, const FrameResult* result);
  // The size a frame may be shrunk to before write() without losing anything (the panel size).
  cv::Size panel_size() const { return render_.size; }
  void close();

 private:
  // Each panel's size (even sides: many codecs refuse odd ones); the video is two panels wide.
  static cv::Size panel_size_for(cv::Size frame_size, int panel_height);

  std::filesystem::path path_;
  const Avatar& avatar_;
  RenderOptions render_;
  WeakPerspectivePose framing_;
  std::unique_ptr<VideoFileWriter> writer_;
  Eigen::VectorXd held_coefficients_;
  Eigen::Vector3d held_rotation_ = Eigen::Vector3d::Zero();
};

}  // namespace facetrack::apps
