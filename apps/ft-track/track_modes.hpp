#pragma once
// ft-track's two modes, each a function of the parsed options (main.cpp parses them).

#include <filesystem>
#include <string>

#include "facetrack/fit/fitter.hpp"
#include "facetrack/retarget/sequence_retargeter.hpp"
#include "facetrack/track/face_detector.hpp"
#include "facetrack/track/tracker.hpp"

namespace facetrack::apps {

// --threads: more than this is a typing mistake, not a machine.
constexpr int kMaxThreads = 256;

struct ImageModeOptions {
  std::filesystem::path model, images, image_root, csv, overlay;
  std::filesystem::path landmarks_3d;  // for the profile-view second pass (ImageAligner)
  bool profile_views = true;
  double profile_yaw = 25.0;
  RefinementOptions refinement;  // the model's landmark refiner after each fit
  FitOptions fit;
  FaceDetectorOptions detector;
  int threads = 1;
};
int track_images(const ImageModeOptions& options);

struct VideoModeOptions {
  std::filesystem::path model, video, csv, overlay, landmarks_3d;
  int camera = -1;  // >= 0: read this camera instead of a file
  bool show_window = true;
  int max_frames = 0;  // 0: all
  int threads = 1;     // OpenMP threads for the fits' landmarks (tracker.*_fit.parallel)
  TrackerOptions tracker;
  // Retargeting in the same pass (when avatar is set).
  std::filesystem::path avatar, prior, render;
  SequenceRetargetOptions retarget;
};
int track_video(const VideoModeOptions& options);

}  // namespace facetrack::apps
