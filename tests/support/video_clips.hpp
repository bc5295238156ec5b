#pragma once
// Short test videos cut from the demo video, for the end-to-end tests of ft-track: a clip of
// some frames, optionally with grey frames inserted where the face leaves the picture.

#include <catch2/catch.hpp>
#include <filesystem>
#include <opencv2/videoio.hpp>

namespace facetrack::testing {

struct ClipCut {
  int first = 0;         // the demo video's frame the clip starts at
  int frames = 24;       // the demo video's frames in the clip (fewer if the video ends)
  int blank_after = -1;  // grey frames are inserted after this many of them (-1: none)
  int blank = 0;         // how many grey frames
};

// Writes the cut to `out` (mp4v at 24 fps, the demo video's frame size).
inline void cut_clip(const std::filesystem::path& demo, const std::filesystem::path& out, const ClipCut& cut) {
  cv::VideoCapture in(demo.string());
  REQUIRE(in.isOpened());
  if (cut.first > 0) in.set(cv::CAP_PROP_POS_FRAMES, cut.first);
  cv::Mat bgr;
  REQUIRE(in.read(bgr));
  cv::VideoWriter writer(out.string(), cv::VideoWriter::fourcc('m', 'p', '4', 'v'), 24.0, bgr.size());
  REQUIRE(writer.isOpened());
  const cv::Mat grey(bgr.size(), CV_8UC3, cv::Scalar(128, 128, 128));
  for (int k = 0; k < cut.frames; ++k) {
    if (k == cut.blank_after)
      for (int b = 0; b < cut.blank; ++b) writer.write(grey);
    writer.write(bgr);
    if (!in.read(bgr)) break;
  }
}

}  // namespace facetrack::testing
