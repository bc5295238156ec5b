#include "video_file_writer.hpp"

#include <random>

#include "facetrack/error.hpp"
#include "facetrack/model_file.hpp"

namespace fs = std::filesystem;

namespace facetrack::apps {

VideoFileWriter::VideoFileWriter(fs::path path, cv::Size frame_size, double fps)
    : path_(std::move(path)), target_(output_file(path_)) {
  std::random_device entropy;
  const fs::path folder = target_.has_parent_path() ? target_.parent_path() : fs::path(".");
  temporary_ =
      folder / ("." + target_.stem().string() + ".partial-" + std::to_string(entropy()) + target_.extension().string());
  writer_.open(temporary_.string(), cv::VideoWriter::fourcc('m', 'p', '4', 'v'), fps > 0 ? fps : 30.0, frame_size);
  if (!writer_.isOpened()) throw Error(path_.string() + ": cannot write the video (no mp4v encoder for this name)");
}

VideoFileWriter::~VideoFileWriter() {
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
