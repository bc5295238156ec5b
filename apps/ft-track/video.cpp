// ft-track --video / --camera: tracks the face through a video, one CSV row per frame.

#include <omp.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/highgui.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <random>

#include "app_common.hpp"
#include "facetrack/core/error.hpp"
#include "facetrack/core/image.hpp"
#include "facetrack/core/landmarks.hpp"
#include "facetrack/core/model_file.hpp"
#include "facetrack/core/tracking_csv.hpp"
#include "facetrack/retarget/animation_prior.hpp"
#include "facetrack/retarget/avatar.hpp"
#include "facetrack/track/drawing.hpp"
#include "facetrack/track/face_model.hpp"
#include "facetrack/track/tracker.hpp"
#include "side_by_side.hpp"
#include "track_modes.hpp"
#include "video_files.hpp"

namespace fs = std::filesystem;

namespace facetrack::apps {

namespace {

cv::VideoCapture open_input(const VideoModeOptions& options) {
  // OpenCV's backends log each one they try; our own error says what went wrong.
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_ERROR);
  cv::VideoCapture capture;
  if (options.camera >= 0) {
    if (!capture.open(options.camera)) throw Error("camera " + std::to_string(options.camera) + ": cannot open it");
    return capture;
  }
  return open_video_file(options.video);
}

void draw_overlay(cv::Mat& bgr, const TrackedFrame& tracked, int frame) {
  if (tracked.success()) {
    draw_landmarks(bgr, tracked.shape);
    if (tracked.head_pose) {
      // Pose axes from the nose tip: x red, y green, z blue (camera axes).
      const Eigen::Matrix3d r = euler_to_matrix(tracked.head_pose->rotation);
      const cv::Point2d origin(tracked.shape(30, 0), tracked.shape(30, 1));
      const double length = 0.6 * ibug68::inter_ocular_distance(tracked.shape);
      const cv::Scalar colours[3] = {{0, 0, 255}, {0, 255, 0}, {255, 0, 0}};
      for (int axis = 0; axis < 3; ++axis) {
        const Eigen::Vector3d d = r.col(axis);
        cv::line(bgr, origin, origin + cv::Point2d(d.x(), d.y()) * length, colours[axis], 2, cv::LINE_AA);
      }
    }
  }
  char text[128];
  std::snprintf(text, sizeof text, "%d %s %.3f", frame, to_string(tracked.status), tracked.confidence);
  cv::putText(bgr, text, cv::Point(8, 20), cv::FONT_HERSHEY_SIMPLEX, 0.5,
              tracked.success() ? cv::Scalar(0, 255, 0) : cv::Scalar(0, 0, 255), 1, cv::LINE_AA);
}

// Retargeting in the same pass (--avatar): the sequence retargeter holds frames back until it has
// chosen the neutral frame, so the rows (and, for --render, the frames, shrunk to the panel size)
// are written when it hands them back.
class OnePassAnimation {
 public:
  explicit OnePassAnimation(const VideoModeOptions& options)
      : avatar_(load_avatar(options.avatar)),
        retargeter_(make_retargeter(avatar_, options)),
        render_path_(options.render) {
    std::fprintf(stderr, "ft-track: avatar %s, %d blendshapes\n", avatar_.source().c_str(), avatar_.num_blendshapes());
  }

  const std::vector<std::string>& names() const { return avatar_.names(); }

  // Adds a tracked frame; writes the rows (and render frames) that are ready.
  void push(FrameResult row, const cv::Mat& bgr, double fps, TrackingCsvWriter& csv) {
    if (!render_path_.empty()) {
      if (!render_) render_ = std::make_unique<SideBySideWriter>(render_path_, avatar_, bgr.size(), fps);
      cv::Mat small;
      cv::resize(bgr, small, render_->panel_size(), 0, 0, cv::INTER_AREA);
      pending_frames_[row.frame] = small;
    }
    write(retargeter_.push(std::move(row)), csv);
  }
  void finish(TrackingCsvWriter& csv) {
    write(retargeter_.finish(), csv);
    if (render_) render_->close();
    const auto& stats = retargeter_.statistics();
    std::fprintf(stderr,
                 "ft-track: %s; %d frames retargeted (%d of %d blendshapes solved), %d solves "
                 "failed, reprojection RMS %.2f px\n",
                 retargeter_.calibration_report().c_str(), stats.retargeted,
                 retargeter_.num_solved(), avatar_.num_blendshapes(), stats.failed_solves, stats.rms_error);
  }

 private:
  static SequenceRetargeter make_retargeter(const Avatar& avatar, const VideoModeOptions& options) {
    const LandmarkModel3D model = LandmarkModel3D::load(beside_avatar(options.avatar, "ibug68_mean_neutral.txt"),
                                                        beside_avatar(options.avatar, "ibug68_identity_basis.txt"));
    AnimationPrior prior;
    if (options.retarget.retarget.prior_weight > 0)
      prior =
          AnimationPrior::read(ModelFile::load(options.prior.empty() ? default_animation_prior_path() : options.prior));
    return SequenceRetargeter(avatar, model, prior, options.retarget);
  }
  void write(const std::vector<FrameResult>& ready, TrackingCsvWriter& csv) {
    for (const auto& row : ready) {
      csv.write(row);
      if (!render_) continue;
      const auto it = pending_frames_.find(row.frame);
      render_->write(it->second, &row);
      pending_frames_.erase(it);
    }
  }

  Avatar avatar_;
  SequenceRetargeter retargeter_;
  std::filesystem::path render_path_;
  std::unique_ptr<SideBySideWriter> render_;
  std::map<int, cv::Mat> pending_frames_;
};

}  // namespace

int track_video(const VideoModeOptions& options) {
  if (options.threads < 1 || options.threads > kMaxThreads)
    throw apps::UsageError("--threads must be in [1, " + std::to_string(kMaxThreads) + "]");
  if (options.max_frames < 0) throw apps::UsageError("--max-frames must be >= 0 (0: all)");
  omp_set_num_threads(options.threads);
  const std::filesystem::path model_path = options.model.empty() ? default_model_path() : options.model;
  std::vector<NamedFile> inputs{{"--model", model_path},
                                {"--video", options.video},
                                {"--prior", options.prior},
                                {"--landmarks-3d", options.landmarks_3d},
                                {"--cascade", options.tracker.detector.frontal_cascade}};
  for (auto& input : avatar_inputs("--avatar", options.avatar)) inputs.push_back(std::move(input));
  check_outputs(inputs, {{"--csv", options.csv}, {"--overlay", options.overlay}, {"--render", options.render}});
  for (const auto& video : {options.overlay, options.render})
    if (!video.empty()) VideoFileWriter::check_name(video);
  // The input is opened first: a bad video is one line, before the model's.
  cv::VideoCapture capture = open_input(options);
  const double fps = video_frame_rate(capture, options.camera >= 0 ? "camera" : options.video.string(), "ft-track");
  const int expected = static_cast<int>(capture.get(cv::CAP_PROP_FRAME_COUNT));
  // A neutral frame past the end would only be found missing after the whole video.
  const int last =
      options.max_frames > 0 && (expected <= 0 || options.max_frames < expected) ? options.max_frames : expected;
  if (!options.avatar.empty() && options.retarget.neutral_frame >= 0 && last > 0 &&
      options.retarget.neutral_frame >= last)
    throw Error(options.video.string() + ": --neutral-frame " + std::to_string(options.retarget.neutral_frame) +
                ": the video has " + std::to_string(last) + " frames (numbered from 0)");
  const FaceModel model = FaceModel::load(model_path);
  std::fprintf(stderr, "ft-track: model %s\n", model_path.string().c_str());
  const HeadPoseEstimator head_pose = head_pose_estimator(model, options.landmarks_3d);
  if (head_pose.empty())
    std::fprintf(stderr,
                 "ft-track: warning: %s has no mean 3D head (a model from before ft-train stored one), so no head "
                 "pose (pose columns are 0) and no profile views; give one with --landmarks-3d, or retrain the "
                 "model\n",
                 model_path.string().c_str());
  Tracker tracker(model, options.tracker, head_pose);
  std::unique_ptr<OnePassAnimation> animation;
  if (!options.avatar.empty()) animation = std::make_unique<OnePassAnimation>(options);
  TrackingCsvWriter csv(options.csv, animation ? animation->names() : std::vector<std::string>{});
  std::unique_ptr<VideoFileWriter> overlay;
  const bool window = options.camera >= 0 && options.show_window && std::getenv("DISPLAY");

  Progress progress("frames", expected > 0 ? expected : 0);
  const auto start = std::chrono::steady_clock::now();
  int frame = 0, longest_loss = 0, current_loss = 0;
  cv::Mat bgr, gray;
  while ((options.max_frames == 0 || frame < options.max_frames) && capture.read(bgr) && !bgr.empty()) {
    gray = to_gray8(bgr);
    const TrackedFrame tracked = tracker.track(gray);
    FrameResult row = to_frame_result(tracked, frame, frame / fps);
    current_loss = row.success ? 0 : current_loss + 1;
    if (animation)
      animation->push(std::move(row), bgr, fps, csv);
    else
      csv.write(row);
    longest_loss = std::max(longest_loss, current_loss);
    if (!options.overlay.empty() || window) {
      if (bgr.channels() == 1) cv::cvtColor(bgr, bgr, cv::COLOR_GRAY2BGR);
      draw_overlay(bgr, tracked, frame);
      if (!options.overlay.empty()) {
        if (!overlay) overlay = std::make_unique<VideoFileWriter>(options.overlay, bgr.size(), fps);
        overlay->write(bgr);
      }
      if (window) {
        cv::imshow("ft-track", bgr);
        if (cv::waitKey(1) == 27) break;  // Esc stops a live session
      }
    }
    ++frame;
    char detail[64];
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::snprintf(detail, sizeof detail, "%.0f fps, %d lost", frame / std::max(elapsed, 1e-9),
                  tracker.statistics().frames - tracker.statistics().tracked);
    progress.update(frame, detail);
  }
  if (frame == 0) throw Error((options.camera >= 0 ? "camera" : options.video.string()) + ": no frames could be read");
  if (options.camera < 0 && (options.max_frames == 0 || frame < options.max_frames))
    warn_if_frames_missing(options.video, frame, expected, "ft-track");
  if (animation) animation->finish(csv);
  csv.close();
  if (overlay) overlay->close();
  progress.finish();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const auto& stats = tracker.statistics();
  std::fprintf(stderr,
               "ft-track: %d frames, %d tracked (%.2f%%, %d in a profile view), longest loss %d frames, %d "
               "re-detections, %d detector runs; %.1f s, %.0f fps\n",
               stats.frames, stats.tracked, 100.0 * stats.tracked / std::max(1, stats.frames), stats.profile_frames,
               longest_loss, stats.redetections, stats.detector_runs, seconds, frame / std::max(seconds, 1e-9));
  return 0;
}

}  // namespace facetrack::apps
