// ft-track: finds the 68 landmarks of the face in still images (--images), or tracks them
// through a video or a camera (--video, --camera). Options bind straight to the library's
// option structs; the work is in images.cpp and video.cpp. The help shows first what a user
// needs; the fitting and tracking knobs are in option groups after it (and in a --config file).

#include <CLI/CLI.hpp>
#include <limits>

#include "app_common.hpp"
#include "facetrack/core/error.hpp"
#include "facetrack/live/vmc.hpp"
#include "retarget_options.hpp"
#include "track_modes.hpp"

using namespace facetrack;

namespace {

// What both modes read from the command line, before it is handed to each mode's options.
struct SharedOptions {
  std::filesystem::path model, csv;
  bool no_profile_views = false;
  bool no_refiner = false;
  bool no_window = false;
  CLI::Option* landmarks_3d = nullptr;  // to tell a given file from the default
  std::string vmc;                      // HOST[:PORT] as given
};

void add_main_options(CLI::App& app, apps::ImageModeOptions& images, apps::VideoModeOptions& video,
                      SharedOptions& shared) {
  app.add_option("--model", shared.model, "Model file from ft-train (default: the shipped models/face68.ftm)");
  auto* images_option =
      app.add_option("--images", images.images, "A folder of images, an image, or a text file listing images");
  auto* video_option = app.add_option("--video", video.video,
                                      "A video file (any format FFmpeg reads) or an image sequence pattern "
                                      "such as frames/%04d.png");
  auto* camera_option = app.add_option(
      "--camera", video.camera,
      "Track live from camera N (or a device or stream OpenCV opens: /dev/video2, rtsp://...), always the newest "
      "frame. With --avatar the neutral face is calibrated live: coefficients from the first tracked frame, the "
      "neutral face refined over the first --live-neutral-seconds; in the window c recalibrates, Esc stops");
  camera_option->type_name("N|URL");
  images_option->excludes(video_option)->excludes(camera_option);
  video_option->excludes(camera_option);
  app.add_option("--csv", shared.csv,
                 "Output CSV. Images: file,success,confidence,x_0..x_67,y_0..y_67. Videos: frame,timestamp,success,"
                 "confidence,x_0..x_67,y_0..y_67,pose_Rx,pose_Ry,pose_Rz,pose_scale,pose_Tx,pose_Ty (0-based "
                 "pixels, radians)")
      ->required();
  app.add_option("--image-root", images.image_root,
                 "Images: folder that relative names in an --images list are relative to (default: the list's)");
  app.add_option("--overlay", images.overlay,
                 "Images: folder for NAME.overlay.jpg with the landmarks drawn. Videos: an .mp4 with landmarks, pose "
                 "axes and status drawn");
  app.add_option("--threads", images.threads,
                 "Images: how many are processed in parallel. Videos: threads for each fit (OpenMP over the landmarks)")
      ->check(CLI::Range(1, apps::kMaxThreads))
      ->capture_default_str();
  app.add_option("--max-frames", video.max_frames, "Videos: stop after this many frames (0: all)")
      ->check(CLI::Range(0, std::numeric_limits<int>::max()))
      ->capture_default_str();
  app.add_option("--avatar", video.avatar,
                 "Videos: also retarget onto this avatar (.glb/.gltf or OBJ folder, e.g. "
                 "$FACETRACK_DATA/avatars/ict-face/ict-face.glb) and append one coefficient column per blendshape")
      ->check(CLI::ExistingPath);
  app.add_option("--render", video.render,
                 "Videos with --avatar: write a side-by-side .mp4 (input with landmarks | animated avatar)");
  app.add_flag("--no-window", shared.no_window,
               "Camera: do not show the live window (in it: c recalibrates the neutral face, Esc stops; Ctrl-C in the "
               "terminal stops too, the outputs written)");
  apps::add_config_option(app);
}

void add_fit_groups(CLI::App& app, apps::ImageModeOptions& images, apps::VideoModeOptions& video) {
  apps::add_fit_options(*app.add_option_group("Still-image fit (advanced)", "The fit of each face in --images"),
                        images.fit, {"", ""});
  apps::add_fit_options(
      *app.add_option_group("Video fit after a detection (advanced)", "The fit from the start regressor's estimate"),
      video.tracker.detection_fit, {"detection-", ""});
  apps::add_fit_options(
      *app.add_option_group("Video fit from the previous frame (advanced)", "The tracking fit of every other frame"),
      video.tracker.tracking_fit, {"tracking-", ""});
}

void add_tracking_group(CLI::App& app, apps::ImageModeOptions& images, apps::VideoModeOptions& video,
                        SharedOptions& shared) {
  CLI::App& group = *app.add_option_group("Detection, tracking and head pose (advanced)");
  group
      .add_option("--min-confidence", video.tracker.min_confidence,
                  "Videos: a fit below this confidence is a lost face (re-detect)")
      ->capture_default_str();
  group
      .add_option("--redetect-interval", video.tracker.redetect_interval,
                  "Videos: while lost, run the detector every N frames")
      ->capture_default_str();
  group
      .add_option("--complete-search-interval", video.tracker.complete_search_interval,
                  "Videos: while lost, after the first --complete-searches-after-loss searches, search the whole "
                  "image completely (every cascade and fallback) every N searches and with the frontal cascade "
                  "alone in between (1: always complete)")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  group
      .add_option("--complete-searches-after-loss", video.tracker.complete_searches_after_loss,
                  "Videos: while lost, the first N whole-image searches are all complete")
      ->capture_default_str()
      ->check(CLI::Range(0, 100000));
  group
      .add_option("--cut-correlation", video.tracker.cut_correlation,
                  "Videos: a frame whose 32 x 32 thumbnail correlates with the previous one's by less than this is a "
                  "hard cut: the face is looked for afresh in the whole image (0: no cut detection)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 0.999));
  apps::add_own_texture_options(group, video.tracker, "Videos");
  group.add_flag("!--no-local-redetection", video.tracker.local_redetection,
                 "Videos: search a lost face in the whole image at once, not near where it was last seen first");
  shared.landmarks_3d =
      group.add_option("--landmarks-3d", video.landmarks_3d,
                       "3D landmarks of a mean head (ICT format, e.g. ibug68_mean_neutral.txt) instead of the model's "
                       "own: the head pose of videos, and choosing the profile views");
  group.add_flag("--no-profile-views", shared.no_profile_views,
                 "Use the frontal patch experts only, however turned the head");
  group.add_flag("!--no-detection-profile-refit", video.tracker.detection_profile_refit,
                 "Videos: fit a detection with the frontal experts only, not also again with the profile view's "
                 "where the head is turned beyond --profile-yaw and that fit is the surer (as still images are)");
  group.add_flag(
      "--no-refiner", shared.no_refiner,
      "Images: keep the fit's landmarks, do not refine them with the model's landmark refiner (videos never do)");
  group.add_flag("!--no-fine-texture-step", images.fine_texture_step.enabled,
                 "End the fits from a detection (every photo's, a video's after each detection) with the texture "
                 "regressor's step, not also the model's fine texture regressor's level");
  group.add_flag("!--no-response-map-step", images.response_map_step.enabled,
                 "End the fits from a detection (every photo's, a video's after each detection) without the model's "
                 "response maps' regressor");
  group.add_flag("!--no-mirrored-fit", images.mirrored_fit.enabled,
                 "Images: fit each photo once, not also flipped left to right with the two fits averaged (the "
                 "mirrored fit doubles the fitting time, a small part of a photo's)");
  group
      .add_option("--mirrored-fit-max-disagreement", images.mirrored_fit.max_disagreement,
                  "Images: average the photo's and the mirrored photo's fits only where they are this close (their "
                  "mean point distance over the inter-ocular distance); else keep the photo's")
      ->capture_default_str()
      ->check(CLI::Range(0.001, 100.0));
  group
      .add_option("--profile-yaw", video.tracker.profile_enter_degrees,
                  "Use a profile view beyond this yaw (degrees; videos leave it again below 0.7 x this)")
      ->capture_default_str();
  group.add_option("--cascade", images.detector.frontal_cascade, "OpenCV cascade of the frontal face detector")
      ->capture_default_str();
  group
      .add_option("--rotated-search", images.detector.rotated_search_degrees,
                  "Where the cascades find no face, search the image turned this many degrees either way (0: off)")
      ->capture_default_str();
  group.add_flag("!--no-hog-fallback", images.detector.hog_fallback,
                 "Do not try dlib's HOG frontal face detector where the upright cascades find no face");
  group
      .add_option("--upright-min-confidence", images.detector.upright_min_confidence,
                  "A fit from an upright cascade box below this confidence is doubted: the other boxes and the "
                  "fallback searches (rotated, HOG, padded) are fitted too, and the first sure fit is taken, else the "
                  "most confident (0: take the upright box as it is)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  group
      .add_option("--padded-search", images.detector.padded_search_border,
                  "After the HOG fallback, search the image with its edges repeated for this fraction of its longer "
                  "side (the frontal cascade and dlib's detector), for a face that fills the picture (0: off)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
}

void add_animation_group(CLI::App& app, apps::VideoModeOptions& video) {
  CLI::App& group = *app.add_option_group("Animation (videos with --avatar)");
  group.add_option("--prior", video.prior, "Animation prior (default: the shipped one)");
  apps::add_retarget_options(group, video.retarget, "", {}, apps::kAnimationPriorWeightLongName);
}

void add_live_group(CLI::App& app, apps::VideoModeOptions& video, SharedOptions& shared) {
  CLI::App& group = *app.add_option_group("Live output and animation files (videos with --avatar; docs/live.md)");
  group.add_option(
      "--vmc", shared.vmc,
      "Send the animation live over the VMC protocol (OSC over UDP) to HOST[:PORT], one bundle per "
      "frame: Blend/Val per blendshape, Blend/Apply, the Head bone, OK (1 tracked, 0 lost) and T. PORT "
      "defaults to " +
          std::to_string(kVmcDefaultPort) +
          ", the protocol's port for a receiving application (a Marionette: EVMC4U, VMC4UE, VMC4B; VSeeFace "
          "and VMagicMirror take it on the port their VMC receiver is set to)");
  group.add_flag("--vmc-capitalised-names", video.vmc_options.capitalise_names,
                 "Send the blendshape names with a capital first letter (EyeBlinkLeft), as perfect-sync VRM models "
                 "name their clips (default: the avatar's, eyeBlinkLeft)");
  group
      .add_option("--ease-seconds", video.live_face.ease_seconds,
                  "--vmc and --livelink-csv: a lost face eases to the neutral pose over this many seconds")
      ->capture_default_str();
  group.add_flag("--realtime", video.realtime,
                 "Play a --video at its own frame rate, dropping frames when tracking falls behind, so that a "
                 "recording can drive an application (a camera always runs in real time)");
  apps::add_animation_file_options(group, video.gltf, video.gltf_head_node, video.livelink_csv);
}

// A camera, --vmc and --realtime drive an application as the frames come: the animation starts
// with the first tracked frame (live calibration), and a neutral frame given by number, which
// holds the frames back until it comes, cannot be used.
void choose_live_output(apps::VideoModeOptions& video, const SharedOptions& shared) {
  if (!shared.vmc.empty()) {
    try {
      video.vmc_options.receiver = parse_udp_endpoint(shared.vmc);
    } catch (const Error& e) {
      throw apps::UsageError(std::string("--vmc ") + e.what());
    }
    video.vmc = true;
  }
  if (video.realtime && video.is_camera()) throw apps::UsageError("--realtime is for --video (a camera always is)");
  const bool live = video.is_camera() || video.vmc || video.realtime;
  if (!live) return;
  if (video.retarget.neutral_frame >= 0)
    throw apps::UsageError(
        "--neutral-frame holds the frames back until that frame comes, so it cannot drive a live output (--camera, "
        "--vmc, --realtime): the neutral face is calibrated live (press c in the window to recalibrate)");
  video.retarget.mode = CalibrationMode::Live;
}

int run(apps::ImageModeOptions& images, apps::VideoModeOptions& video, const SharedOptions& shared) {
  // Without --landmarks-3d the model's mean head is used; a given file must exist.
  std::error_code ec;
  if (shared.landmarks_3d->count() > 0 && !std::filesystem::is_regular_file(video.landmarks_3d, ec))
    throw Error(video.landmarks_3d.string() + ": --landmarks-3d: no such file");
  images.model = video.model = shared.model;
  images.csv = video.csv = shared.csv;
  images.landmarks_3d = video.landmarks_3d;
  images.profile_views = video.tracker.profile_views = !shared.no_profile_views;
  images.refinement.enabled = !shared.no_refiner;  // videos: off (TrackerOptions::refinement)
  video.tracker.detection_fine_texture_step = images.fine_texture_step;
  video.tracker.detection_response_map_step = images.response_map_step;
  images.profile_yaw = video.tracker.profile_enter_degrees;
  video.tracker.profile_leave_degrees = 0.7 * video.tracker.profile_enter_degrees;
  video.tracker.detector = images.detector;
  video.overlay = images.overlay;
  video.show_window = !shared.no_window;
  if (!images.images.empty()) {
    // Options of the other mode would be silently ignored.
    for (const auto& [given, name] :
         {std::pair{!video.avatar.empty(), "--avatar"}, std::pair{!video.render.empty(), "--render"},
          std::pair{!video.prior.empty(), "--prior"}, std::pair{!shared.vmc.empty(), "--vmc"},
          std::pair{video.realtime, "--realtime"}, std::pair{!video.livelink_csv.empty(), "--livelink-csv"},
          std::pair{!video.gltf.empty(), "--gltf"}})
      if (given) throw apps::UsageError(std::string(name) + " is for videos (--video, --camera), not --images");
    apps::validate_usage(images.fit, images.detector);
    return apps::track_images(images);
  }
  if (video.video.empty() && !video.is_camera()) throw apps::UsageError("give --images, --video or --camera");
  if (!images.image_root.empty()) throw apps::UsageError("--image-root is for --images lists, not videos");
  video.threads = images.threads;
  video.tracker.detection_fit.parallel = video.tracker.tracking_fit.parallel = images.threads > 1;
  choose_live_output(video, shared);
  apps::validate_usage(video.tracker, video.retarget, video.live_face);
  for (const auto& [given, name] :
       {std::pair{!video.render.empty(), "--render"}, std::pair{video.vmc, "--vmc"},
        std::pair{!video.livelink_csv.empty(), "--livelink-csv"}, std::pair{!video.gltf.empty(), "--gltf"}})
    if (given && video.avatar.empty()) throw apps::UsageError(std::string(name) + " needs --avatar");
  return apps::track_video(video);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"ft-track: find the 68 iBUG landmarks in images, or track them through a video or a camera"};
  apps::ImageModeOptions images;
  apps::VideoModeOptions video;
  SharedOptions shared;
  add_main_options(app, images, video, shared);
  add_fit_groups(app, images, video);
  add_tracking_group(app, images, video, shared);
  add_animation_group(app, video);
  add_live_group(app, video, shared);
  return apps::run_tool("ft-track", app, argc, argv, [&] { return run(images, video, shared); });
}
