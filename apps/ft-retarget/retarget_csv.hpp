#pragma once
// ft-retarget's work, as a function of the parsed options (main.cpp binds them): read a
// tracking CSV, retarget its frames onto the avatar, and write the CSV, the glTF animation and
// the side-by-side video, all committed together.

#include <filesystem>

#include "facetrack/retarget/avatar_render.hpp"
#include "facetrack/retarget/sequence_retargeter.hpp"

namespace facetrack::apps {

struct RetargetToolOptions {
  std::filesystem::path landmarks_csv;  // the input
  std::filesystem::path avatar, avatar_landmarks, landmark_mean, landmark_basis, prior;
  std::filesystem::path out_csv, out_render, out_gltf;
  std::filesystem::path video;  // the tracked video, for --render
  bool no_prior = false;
  bool include_gaze = false;  // solve the eye-gaze shapes too (removes "eyeLook" from the excluded)
  double fps = 0.0;           // 0: from the CSV's timestamps, or the video's
  int panel_height = 0;       // 0: the video's
  SequenceRetargetOptions sequence;
  RenderOptions render;
};

// Throws UsageError for options that contradict each other or are out of range, Error for bad
// input; returns the exit code.
int retarget_tracking_csv(RetargetToolOptions options);

}  // namespace facetrack::apps
