#pragma once
// ft-track's two modes, each a function of the parsed options (main.cpp parses them).

#include <filesystem>
#include <string>

#include "facetrack/fit/fitter.hpp"
#include "facetrack/live/live_face.hpp"
#include "facetrack/live/vmc.hpp"
#include "facetrack/retarget/sequence_retargeter.hpp"
#include "facetrack/track/face_detector.hpp"
#include "facetrack/track/image_aligner.hpp"
#include "facetrack/track/tracker.hpp"

namespace facetrack::apps {

// --threads: more than this is a typing mistake, not a machine.
constexpr int kMaxThreads = 256;

struct ImageModeOptions {
  std::filesystem::path model, images, image_root, csv, overlay;
  std::filesystem::path landmarks_3d;  // for the profile-view second pass (ImageAligner)
  bool profile_views = true;
  double profile_yaw = 25.0;
  RefinementOptions refinement;              // the model's landmark refiner after each fit
  MirroredFitOptions mirrored_fit;           // each photo fitted mirrored too, and the fits averaged
  FineTextureStepOptions fine_texture_step;  // the model's fine texture regressor's level after each fit
  ResponseMapStepOptions response_map_step;  // then the model's response maps' regressor
  FitOptions fit;
  FaceDetectorOptions detector;
  int threads = 1;
};
int track_images(const ImageModeOptions& options);

struct VideoModeOptions {
  std::filesystem::path model, video, csv, overlay, landmarks_3d;
  // Non-empty: read this camera instead of a file: its number (0, 1, ...), or a device path or a
  // stream URL that OpenCV opens (/dev/video2, rtsp://..., http://.../video).
  std::string camera;
  bool is_camera() const { return !camera.empty(); }
  bool show_window = true;
  int max_frames = 0;  // 0: all
  int threads = 1;     // OpenMP threads for the fits' landmarks (tracker.*_fit.parallel)
  TrackerOptions tracker;
  // Retargeting in the same pass (when avatar is set).
  std::filesystem::path avatar, prior, render;
  SequenceRetargetOptions retarget;
  // Animation outputs of the same pass (with avatar): the Live Link Face CSV and the avatar's
  // glTF file with the animation (docs/live.md).
  std::filesystem::path livelink_csv, gltf;
  std::string gltf_head_node;  // empty: found (gltf_animation.hpp)
  // Live output: the VMC protocol to vmc.receiver when `vmc` is set (with avatar).
  bool vmc = false;
  VmcOptions vmc_options;
  LiveFaceOptions live_face;
  // A video file played at its own frame rate, dropping frames when behind (a camera always is).
  bool realtime = false;
};
int track_video(const VideoModeOptions& options);

}  // namespace facetrack::apps
