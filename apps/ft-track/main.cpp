// ft-track: finds the 68 landmarks of the face in still images (--images), or tracks them
// through a video or a camera (--video, --camera). Options bind straight to the library's
// option structs; the work is in images.cpp and video.cpp.

#include <CLI/CLI.hpp>
#include <limits>

#include "app_common.hpp"
#include "retarget_options.hpp"
#include "facetrack/core/error.hpp"
#include "track_modes.hpp"

using namespace facetrack;

namespace {

void add_fit_options(CLI::App& app, FitOptions& fit, std::string& approximation, std::string& method,
                     const std::string& prefix, const std::string& what) {
  app.add_option("--" + prefix + "method", method,
                 what + ": clm (patch experts and shape prior) or clm+aam (plus the texture term, eq. 8)")
      ->check(CLI::IsMember({"clm", "clm+aam"}))
      ->capture_default_str();
  app.add_option("--" + prefix + "texture-weight", fit.texture_weight,
                 what + ": w of eq. 8 for clm+aam (w1 with --" + prefix + "adaptive-weight)")
      ->capture_default_str();
  apps::add_texture_descent_option(app, prefix + "texture-descent", fit.texture_descent, what + ": ");
  app.add_flag("--" + prefix + "adaptive-weight", fit.adaptive_texture_weight,
               what + ": adapt w per iteration by eq. 18 (clm+aam)");
  app.add_option("--" + prefix + "windows", fit.windows, what + ": search window per scale, coarse to fine (odd)")
      ->capture_default_str();
  app.add_option("--" + prefix + "rigid-iterations", fit.rigid_iterations, what + ": pose-only steps per scale")
      ->capture_default_str();
  app.add_option("--" + prefix + "iterations", fit.iterations, what + ": full steps per scale")->capture_default_str();
  app.add_option("--" + prefix + "prior-weight", fit.prior_weight, what + ": weight of the shape prior")
      ->capture_default_str();
  app.add_option("--" + prefix + "response", approximation,
                 what + ": response map approximation, gaussian (the paper's eq. 5) or kde (mean-shift)")
      ->check(CLI::IsMember({"gaussian", "kde"}))
      ->capture_default_str();
}

FitMethod method_of(const std::string& name) {
  return name == "clm+aam" ? FitMethod::ClmAam : FitMethod::Clm;
}

ResponseApproximation approximation_of(const std::string& name) {
  return name == "kde" ? ResponseApproximation::KdeMeanShift : ResponseApproximation::Gaussian;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"ft-track: find the 68 iBUG landmarks in images, or track them through a video or a camera"};
  apps::ImageModeOptions images;
  apps::VideoModeOptions video;
  std::filesystem::path model, csv;
  std::string image_response = "gaussian", detection_response = "gaussian", tracking_response = "gaussian";
  // The defaults are what measured best (docs/results.md).
  std::string image_method = "clm+aam", detection_method = "clm+aam", tracking_method = "clm+aam";
  bool no_window = false;

  app.add_option("--model", model, "Model file from ft-train (default: the shipped models/face68.ftm)");
  auto* images_option =
      app.add_option("--images", images.images, "A folder of images, an image, or a text file listing images");
  auto* video_option = app.add_option("--video", video.video,
                                      "A video file (any format FFmpeg reads) or an image sequence pattern "
                                      "such as frames/%04d.png");
  auto* camera_option = app.add_option("--camera", video.camera, "Track live from camera N");
  images_option->excludes(video_option)->excludes(camera_option);
  video_option->excludes(camera_option);
  app.add_option("--csv", csv,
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
  add_fit_options(app, images.fit, image_response, image_method, "", "Images");

  add_fit_options(app, video.tracker.detection_fit, detection_response, detection_method, "detection-",
                  "Videos, fit after a detection");
  add_fit_options(app, video.tracker.tracking_fit, tracking_response, tracking_method, "tracking-",
                  "Videos, fit from the previous frame");
  app.add_option("--min-confidence", video.tracker.min_confidence,
                 "Videos: a fit below this confidence is a lost face (re-detect)")
      ->capture_default_str();
  app.add_option("--redetect-interval", video.tracker.redetect_interval,
                 "Videos: while lost, run the detector every N frames")
      ->capture_default_str();
  auto* landmarks_3d_option = app.add_option(
      "--landmarks-3d", video.landmarks_3d,
      "3D landmarks of a mean head (ICT format, e.g. ibug68_mean_neutral.txt) instead of the model's own: the head "
      "pose of videos, and choosing the profile views");
  bool no_profile_views = false;
  app.add_flag("--no-profile-views", no_profile_views, "Use the frontal patch experts only, however turned the head");
  app.add_option("--profile-yaw", video.tracker.profile_enter_degrees,
                 "Use a profile view beyond this yaw (degrees; videos leave it again below 0.7 x this)")
      ->capture_default_str();
  app.add_option("--max-frames", video.max_frames, "Videos: stop after this many frames (0: all)")
      ->check(CLI::Range(0, std::numeric_limits<int>::max()))
      ->capture_default_str();
  app.add_option("--avatar", video.avatar,
                 "Videos: also retarget onto this avatar (.glb/.gltf or OBJ folder, e.g. "
                 "$FACETRACK_DATA/avatars/ict-face/ict-face.glb) and append one coefficient column per blendshape")
      ->check(CLI::ExistingPath);
  app.add_option("--prior", video.prior, "Videos with --avatar: animation prior (default: the shipped one)");
  app.add_option("--render", video.render,
                 "Videos with --avatar: write a side-by-side .mp4 (input with landmarks | animated avatar)");
  apps::add_retarget_options(app, video.retarget, "Animation (videos with --avatar)");
  app.add_flag("--no-window", no_window, "Camera: do not show the live window");
  app.add_option("--cascade", images.detector.frontal_cascade, "OpenCV cascade of the frontal face detector")
      ->capture_default_str();
  app.add_option("--rotated-search", images.detector.rotated_search_degrees,
                 "Where the cascades find no face, search the image turned this many degrees either way (0: off)")
      ->capture_default_str();
  return apps::run_tool("ft-track", app, argc, argv, [&] {
    // Without --landmarks-3d the model's mean head is used; a given file must exist.
    std::error_code ec;
    if (landmarks_3d_option->count() > 0 && !std::filesystem::is_regular_file(video.landmarks_3d, ec))
      throw Error(video.landmarks_3d.string() + ": --landmarks-3d: no such file");
    images.model = video.model = model;
    images.landmarks_3d = video.landmarks_3d;
    images.profile_views = video.tracker.profile_views = !no_profile_views;
    images.profile_yaw = video.tracker.profile_enter_degrees;
    video.tracker.profile_leave_degrees = 0.7 * video.tracker.profile_enter_degrees;
    images.csv = video.csv = csv;
    images.fit.approximation = approximation_of(image_response);
    images.fit.method = method_of(image_method);
    video.tracker.detection_fit.method = method_of(detection_method);
    video.tracker.tracking_fit.method = method_of(tracking_method);
    video.tracker.detection_fit.approximation = approximation_of(detection_response);
    video.tracker.tracking_fit.approximation = approximation_of(tracking_response);
    video.tracker.detector = images.detector;
    video.overlay = images.overlay;
    video.show_window = !no_window;
    if (!images.images.empty()) {
      // Options of the other mode would be silently ignored.
      for (const auto& [given, name] :
           {std::pair{!video.avatar.empty(), "--avatar"}, std::pair{!video.render.empty(), "--render"},
            std::pair{!video.prior.empty(), "--prior"}})
        if (given) throw apps::UsageError(std::string(name) + " is for videos (--video, --camera), not --images");
      apps::validate_usage(images.fit, images.detector);
      return apps::track_images(images);
    }
    if (video.video.empty() && video.camera < 0) throw apps::UsageError("give --images, --video or --camera");
    if (!images.image_root.empty()) throw apps::UsageError("--image-root is for --images lists, not videos");
    video.threads = images.threads;
    video.tracker.detection_fit.parallel = video.tracker.tracking_fit.parallel = images.threads > 1;
    apps::validate_usage(video.tracker, video.retarget);
    if (video.avatar.empty() && !video.render.empty()) throw apps::UsageError("--render needs --avatar");
    return apps::track_video(video);
  });
}
