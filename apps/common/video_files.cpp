#include "video_files.hpp"

#include <algorithm>
#include <cctype>
#include <random>

#include "facetrack/core/error.hpp"
#include "facetrack/core/interrupt_cleanup.hpp"
#include "facetrack/core/output_file.hpp"

namespace fs = std::filesystem;

namespace facetrack::apps {

cv::VideoCapture open_video_file(const fs::path& video) {
  const std::string name = video.string();
  std::error_code ec;
  // A printf pattern ("frames/%04d.png") names an image sequence; anything else must exist.
  const bool pattern = name.find('%') != std::string::npos;
  if (!pattern && !fs::is_regular_file(video, ec)) throw Error(name + ": no such video file");
  if (!pattern && fs::file_size(video, ec) == 0) throw Error(name + ": the video file is empty");
  cv::VideoCapture capture;
  try {
    // FFmpeg explicitly: other backends print their own errors for a file they refuse.
    capture.open(name, pattern ? cv::CAP_IMAGES : cv::CAP_FFMPEG);
  } catch (const cv::Exception& e) {
    throw Error(name + ": cannot open the video (" + e.msg + ")");
  }
  if (!capture.isOpened()) throw Error(name + ": cannot open the video (not a video, or corrupt)");
  return capture;
}

VideoFileWriter::VideoFileWriter(fs::path path, cv::Size frame_size, double fps)
    : path_(std::move(path)), target_(output_file(path_)) {
  std::random_device entropy;
  const fs::path folder = target_.has_parent_path() ? target_.parent_path() : fs::path(".");
  temporary_ =
      folder / ("." + target_.stem().string() + ".partial-" + std::to_string(entropy()) + target_.extension().string());
  check_name(path_);
  // FFmpeg, as for reading: other backends print their own errors for a name they refuse.
  writer_.open(temporary_.string(), cv::CAP_FFMPEG, cv::VideoWriter::fourcc('m', 'p', '4', 'v'), fps > 0 ? fps : 30.0,
               frame_size);
  if (!writer_.isOpened()) throw Error(path_.string() + ": cannot write the video (no mp4v encoder for this name)");
  register_temporary_file(temporary_);
}

void VideoFileWriter::check_name(const fs::path& path) {
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  for (const char* known : {".mp4", ".mov", ".avi", ".mkv"})
    if (extension == known) return;
  throw Error(path.string() + ": a video needs the extension .mp4, .mov, .avi or .mkv (it tells the container)");
}

VideoFileWriter::~VideoFileWriter() {
  unregister_temporary_file(temporary_);
  if (closed_) return;
  writer_.release();
  std::error_code ec;
  fs::remove(temporary_, ec);
}

void VideoFileWriter::close() {
  if (closed_) return;
  writer_.release();
  std::error_code ec;
  fs::rename(temporary_, target_, ec);
  if (ec) {
    fs::remove(temporary_, ec);
    throw Error(path_.string() + ": cannot replace the file: " + ec.message());
  }
  closed_ = true;
}

}  // namespace facetrack::apps
