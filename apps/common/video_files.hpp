#pragma once
// Video files of the tools: opening an input video with one clear error, and writing an output
// video safely.

#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

namespace facetrack::apps {

// Opens a video file (through FFmpeg) or a printf pattern of images such as "frames/%04d.png".
// Throws Error naming the file when it does not exist, is a folder, a device or a pipe, is
// empty, or is not a video; and for an image sequence whose pattern has not one %d or %0Nd, that
// does not start at frame 0 or 1, or that has a gap (OpenCV would stop there without a word).
cv::VideoCapture open_video_file(const std::filesystem::path& video);

// The frame rate a tool uses for a video: the container's, when it is plausible (1 to 1,000
// fps); else kDefaultFrameRate, with a warning on stderr when the container gave a bad one (an
// mp4 whose time scale is 0 says 1/512 fps).
constexpr double kMinFrameRate = 1.0, kMaxFrameRate = 1000.0, kDefaultFrameRate = 25.0;
double video_frame_rate(const cv::VideoCapture& capture, const std::filesystem::path& video, const char* tool);

// A warning on stderr when a video ended after fewer frames than its container declares
// (`declared_frames`, CAP_PROP_FRAME_COUNT; 0 when unknown), which a damaged file or one whose
// timing the decoder cannot follow (an mp4 time scale of 0) gives. Call it when reading stopped
// because no frame came, not at a frame limit.
void warn_if_frames_missing(const std::filesystem::path& video, int frames_read, double declared_frames,
                            const char* tool);

// The frame sizes the mp4v encoder writes.
constexpr int kMinVideoSide = 2, kMaxVideoSide = 8191;

// An .mp4 (mp4v) written to a hidden temporary name beside the output, with the output's
// extension (which tells OpenCV the container), and renamed onto the output by close().
// Destroying it unclosed removes the temporary file, so a failed run never leaves half a video
// or replaces an existing one. Used by ft-track --overlay and by the side-by-side --render.
class VideoFileWriter {
 public:
  // Throws Error (naming `path`) when the file cannot be created: no such folder, not a regular
  // file (facetrack::output_file), a frame size outside kMinVideoSide..kMaxVideoSide, or no mp4v
  // encoder.
  VideoFileWriter(std::filesystem::path path, cv::Size frame_size, double fps);
  ~VideoFileWriter();
  VideoFileWriter(const VideoFileWriter&) = delete;
  VideoFileWriter& operator=(const VideoFileWriter&) = delete;

  // Throws Error unless the name ends in .mp4, .mov, .avi or .mkv (checked by the constructor
  // too; the tools call it before their long work).
  static void check_name(const std::filesystem::path& path);
  // Throws Error (naming `path`: the user's name, also for a writer given a staging name) for a
  // frame size outside kMinVideoSide..kMaxVideoSide.
  static void check_frame_size(const std::filesystem::path& path, cv::Size frame_size);

  void write(const cv::Mat& frame) { writer_.write(frame); }
  void close();  // throws Error when the rename fails
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_, target_, temporary_;
  cv::VideoWriter writer_;
  bool closed_ = false;
};

}  // namespace facetrack::apps
