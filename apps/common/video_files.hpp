#pragma once
// Video files of the tools: opening an input video with one clear error, and writing an output
// video safely.

#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

namespace facetrack::apps {

// Opens a video file (through FFmpeg) or a printf pattern of images such as "frames/%04d.png".
// Throws Error naming the file when it does not exist, is empty, or is not a video.
cv::VideoCapture open_video_file(const std::filesystem::path& video);

// An .mp4 (mp4v) written to a hidden temporary name beside the output, with the output's
// extension (which tells OpenCV the container), and renamed onto the output by close().
// Destroying it unclosed removes the temporary file, so a failed run never leaves half a video
// or replaces an existing one. Used by ft-track --overlay and by the side-by-side --render.
class VideoFileWriter {
 public:
  // Throws Error (naming `path`) when the file cannot be created: no such folder, not a regular
  // file (facetrack::output_file), or no mp4v encoder.
  VideoFileWriter(std::filesystem::path path, cv::Size frame_size, double fps);
  ~VideoFileWriter();
  VideoFileWriter(const VideoFileWriter&) = delete;
  VideoFileWriter& operator=(const VideoFileWriter&) = delete;

  // Throws Error unless the name ends in .mp4, .mov, .avi or .mkv (checked by the constructor
  // too; the tools call it before their long work).
  static void check_name(const std::filesystem::path& path);

  void write(const cv::Mat& frame) { writer_.write(frame); }
  void close();  // throws Error when the rename fails
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_, target_, temporary_;
  cv::VideoWriter writer_;
  bool closed_ = false;
};

}  // namespace facetrack::apps
