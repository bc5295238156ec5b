#include "video_files.hpp"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <random>
#include <string>

#include "facetrack/core/error.hpp"
#include "facetrack/core/interrupt_cleanup.hpp"
#include "facetrack/core/output_file.hpp"

namespace fs = std::filesystem;

namespace facetrack::apps {

namespace {

// An image sequence's file name pattern, e.g. "frames/%04d.png": the text before and after its
// one integer conversion ("%d" or "%0Nd") in the file name.
struct SequencePattern {
  fs::path folder;
  std::string prefix, conversion, suffix;

  fs::path file(long index) const {
    char number[32];
    std::snprintf(number, sizeof number, conversion.c_str(), index);
    return folder / (prefix + number + suffix);
  }
  // The frame index a file name stands for, or -1.
  long index_of(const std::string& name) const {
    if (name.size() <= prefix.size() + suffix.size() || name.compare(0, prefix.size(), prefix) != 0 ||
        name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0)
      return -1;
    const std::string digits = name.substr(prefix.size(), name.size() - prefix.size() - suffix.size());
    if (digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string::npos) return -1;
    return std::stol(digits);
  }
};

// Throws Error unless the file name holds exactly one "%d" or "%0Nd" (and no other '%' but
// "%%"): anything else would be handed to printf.
SequencePattern parse_sequence_pattern(const fs::path& video) {
  const std::string name = video.filename().string();
  const std::string usage = video.string() +
                            ": an image sequence names its frames with one %d or %0Nd in the file name "
                            "(e.g. frames/%04d.png)";
  if (video.parent_path().string().find('%') != std::string::npos) throw Error(usage);
  SequencePattern pattern{video.parent_path(), {}, {}, {}};
  for (std::size_t i = 0; i < name.size(); ++i) {
    if (name[i] != '%') {
      (pattern.conversion.empty() ? pattern.prefix : pattern.suffix) += name[i];
      continue;
    }
    if (i + 1 < name.size() && name[i + 1] == '%') {
      (pattern.conversion.empty() ? pattern.prefix : pattern.suffix) += '%';
      ++i;
      continue;
    }
    std::size_t end = i + 1;
    while (end < name.size() && end - i <= 3 && std::isdigit(static_cast<unsigned char>(name[end]))) ++end;
    if (!pattern.conversion.empty() || end >= name.size() || name[end] != 'd') throw Error(usage);
    pattern.conversion = name.substr(i, end - i) + "ld";
    i = end;
  }
  if (pattern.conversion.empty()) throw Error(usage);
  return pattern;
}

// Refuses an image sequence with a gap: OpenCV would stop at the first missing frame without a
// word. The sequence starts at frame 0 or 1, as OpenCV's reader expects.
void check_image_sequence(const fs::path& video) {
  const SequencePattern pattern = parse_sequence_pattern(video);
  std::error_code ec;
  long first = 0;
  if (!fs::exists(pattern.file(0), ec)) first = 1;
  if (!fs::exists(pattern.file(first), ec))
    throw Error(video.string() + ": no first frame (neither " + pattern.file(0).string() + " nor " +
                pattern.file(1).string() + " exists)");
  long end = first;
  while (fs::exists(pattern.file(end), ec)) ++end;
  long later = -1;
  for (const auto& entry : fs::directory_iterator(pattern.folder.empty() ? fs::path(".") : pattern.folder, ec)) {
    const long index = pattern.index_of(entry.path().filename().string());
    if (index > end && (later < 0 || index < later)) later = index;
  }
  if (later >= 0)
    throw Error(video.string() + ": " + pattern.file(end).string() + " is missing, but the sequence goes on (" +
                pattern.file(later).string() + "); number the frames without gaps");
}

}  // namespace

cv::VideoCapture open_video_file(const fs::path& video) {
  const std::string name = video.string();
  std::error_code ec;
  // A printf pattern ("frames/%04d.png") names an image sequence; anything else must be a file.
  const bool pattern = name.find('%') != std::string::npos;
  if (pattern) {
    check_image_sequence(video);
  } else {
    const fs::file_status status = fs::status(video, ec);
    if (!fs::exists(status)) throw Error(name + ": no such video file");
    if (fs::is_directory(status))
      throw Error(name + ": is a folder, not a video file (image frames are given as a pattern, e.g. frames/%04d.png)");
    if (!fs::is_regular_file(status))
      throw Error(name + ": not a regular file (a device or a pipe is not read as a video)");
    if (fs::file_size(video, ec) == 0) throw Error(name + ": the video file is empty");
  }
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

double video_frame_rate(const cv::VideoCapture& capture, const fs::path& video, const char* tool) {
  const double fps = capture.get(cv::CAP_PROP_FPS);
  if (fps >= kMinFrameRate && fps <= kMaxFrameRate) return fps;
  if (fps > 0)
    std::fprintf(stderr, "%s: warning: %s: a frame rate of %g fps is not plausible; %g fps is used\n", tool,
                 video.string().c_str(), fps, kDefaultFrameRate);
  return kDefaultFrameRate;
}

void warn_if_frames_missing(const fs::path& video, int frames_read, double declared_frames, const char* tool) {
  if (declared_frames > 0 && frames_read < declared_frames)
    std::fprintf(stderr,
                 "%s: warning: %s: read %d of the %.0f frames its container declares (the rest could not be "
                 "decoded: a damaged file, or timing the decoder cannot follow)\n",
                 tool, video.string().c_str(), frames_read, declared_frames);
}

void VideoFileWriter::check_frame_size(const fs::path& path, cv::Size frame_size) {
  if (frame_size.width < kMinVideoSide || frame_size.height < kMinVideoSide || frame_size.width > kMaxVideoSide ||
      frame_size.height > kMaxVideoSide)
    throw Error(path.string() + ": cannot write a video of " + std::to_string(frame_size.width) + " x " +
                std::to_string(frame_size.height) + " pixels (an mp4v video has " + std::to_string(kMinVideoSide) +
                " to " + std::to_string(kMaxVideoSide) + " pixels on each side)");
}

VideoFileWriter::VideoFileWriter(fs::path path, cv::Size frame_size, double fps)
    : path_(std::move(path)), target_(output_file(path_)) {
  std::random_device entropy;
  const fs::path folder = target_.has_parent_path() ? target_.parent_path() : fs::path(".");
  temporary_ =
      folder / ("." + target_.stem().string() + ".partial-" + std::to_string(entropy()) + target_.extension().string());
  check_name(path_);
  check_frame_size(path_, frame_size);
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
