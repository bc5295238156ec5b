// ft-track --video / --camera: tracks the face through a video, one CSV row per frame; with
// --avatar the animation and its outputs come along in the same pass (one_pass_animation.hpp).

#include <omp.h>

#include <chrono>
#include <csignal>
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
#include "frame_source.hpp"
#include "one_pass_animation.hpp"
#include "staged_outputs.hpp"
#include "track_modes.hpp"
#include "video_files.hpp"

namespace fs = std::filesystem;

namespace facetrack::apps {

namespace {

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

// Before any work: the options, the files read and written, and (for a given neutral frame) that
// the video has it.
void check_video_run(const VideoModeOptions& options, const std::filesystem::path& model_path) {
  if (options.threads < 1 || options.threads > kMaxThreads)
    throw apps::UsageError("--threads must be in [1, " + std::to_string(kMaxThreads) + "]");
  if (options.max_frames < 0) throw apps::UsageError("--max-frames must be >= 0 (0: all)");
  std::vector<NamedFile> inputs{{"--model", model_path},
                                {"--video", options.video},
                                {"--prior", options.prior},
                                {"--landmarks-3d", options.landmarks_3d},
                                {"--cascade", options.tracker.detector.frontal_cascade}};
  for (auto& input : avatar_inputs("--avatar", options.avatar)) inputs.push_back(std::move(input));
  check_outputs(inputs, {{"--csv", options.csv},
                         {"--overlay", options.overlay},
                         {"--render", options.render},
                         {"--livelink-csv", options.livelink_csv},
                         {"--gltf", options.gltf}});
  for (const auto& video : {options.overlay, options.render})
    if (!video.empty()) VideoFileWriter::check_name(video);
}

void check_neutral_frame(const VideoModeOptions& options, int expected) {
  // A neutral frame past the end would only be found missing after the whole video.
  const int last =
      options.max_frames > 0 && (expected <= 0 || options.max_frames < expected) ? options.max_frames : expected;
  if (!options.avatar.empty() && options.retarget.neutral_frame >= 0 && last > 0 &&
      options.retarget.neutral_frame >= last)
    throw Error(options.video.string() + ": --neutral-frame " + std::to_string(options.retarget.neutral_frame) +
                ": the video has " + std::to_string(last) + " frames (numbered from 0)");
}

Tracker make_tracker(const VideoModeOptions& options, const std::filesystem::path& model_path, FaceModel& model) {
  model = FaceModel::load(model_path);
  std::fprintf(stderr, "ft-track: model %s\n", model_path.string().c_str());
  const HeadPoseEstimator head_pose = head_pose_estimator(model, options.landmarks_3d);
  if (head_pose.empty())
    std::fprintf(stderr,
                 "ft-track: warning: %s has no mean 3D head (a model from before ft-train stored one), so no head "
                 "pose (pose columns are 0) and no profile views; give one with --landmarks-3d, or retrain the "
                 "model\n",
                 model_path.string().c_str());
  return Tracker(model, options.tracker, head_pose);
}

// The window's keys: Esc stops a live session, c recalibrates the neutral face.
bool handle_window(cv::Mat& bgr, OnePassAnimation* animation) {
  cv::putText(bgr, animation ? "c: recalibrate   Esc: stop" : "Esc: stop", cv::Point(8, bgr.rows - 10),
              cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  cv::imshow("ft-track", bgr);
  const int key = cv::waitKey(1);
  if (key == 27) return false;
  if ((key == 'c' || key == 'C') && animation) {
    animation->recalibrate();
    std::fprintf(stderr, "\nft-track: recalibrating the neutral face: look at the camera with a relaxed face\n");
  }
  return true;
}

// A camera session has no end of its own: the first SIGINT (Ctrl-C) ends it as Esc does, with
// its outputs written; a second one interrupts it as it does any tool (the temporary files
// removed, the old outputs kept: install_interrupt_cleanup).
volatile std::sig_atomic_t stop_requested = 0;
void (*interrupt_cleanup)(int) = SIG_DFL;

extern "C" void request_stop(int) {
  stop_requested = 1;
  std::signal(SIGINT, interrupt_cleanup);
}

void print_summary(const Tracker& tracker, const FrameSource& source, int frames, int longest_loss, double seconds) {
  const auto& stats = tracker.statistics();
  std::fprintf(stderr,
               "ft-track: %d frames, %d tracked (%.2f%%, %d in a profile view), longest loss %d frames, %d "
               "re-detections (%d near the lost face), %d detector runs, %d hard cuts; %.1f s, %.0f fps\n",
               stats.frames, stats.tracked, 100.0 * stats.tracked / std::max(1, stats.frames), stats.profile_frames,
               longest_loss, stats.redetections, stats.local_redetections, stats.detector_runs, stats.cuts, seconds,
               frames / std::max(seconds, 1e-9));
  if (source.dropped() > 0)
    std::fprintf(stderr, "ft-track: %d frames dropped to keep up with real time\n", source.dropped());
}

}  // namespace

int track_video(const VideoModeOptions& options) {
  const std::filesystem::path model_path = options.model.empty() ? default_model_path() : options.model;
  check_video_run(options, model_path);
  omp_set_num_threads(options.threads);
  // OpenCV's own pool too (warps, filters, conversions): at one thread it only adds hand-offs.
  cv::setNumThreads(options.threads);
  // The input is opened first: a bad video is one line, before the model's.
  const std::unique_ptr<FrameSource> source = FrameSource::open(options);
  check_neutral_frame(options, source->expected_frames());
  FaceModel model;
  Tracker tracker = make_tracker(options, model_path, model);
  // Every output is written under a staging name and renamed when all are complete.
  StagedOutputs staged;
  std::unique_ptr<OnePassAnimation> animation;
  if (!options.avatar.empty()) animation = std::make_unique<OnePassAnimation>(options, staged);
  TrackingCsvWriter csv(staged.stage(options.csv), animation ? animation->names() : std::vector<std::string>{});
  std::unique_ptr<VideoFileWriter> overlay;
  const bool window = options.is_camera() && options.show_window && std::getenv("DISPLAY");

  Progress progress("frames", source->expected_frames());
  const auto start = std::chrono::steady_clock::now();
  int frames = 0, longest_loss = 0, current_loss = 0;
  CapturedFrame captured;
  if (options.is_camera()) interrupt_cleanup = std::signal(SIGINT, request_stop);
  while (!stop_requested && source->next(captured)) {
    cv::Mat& bgr = captured.bgr;
    const TrackedFrame tracked = tracker.track(to_gray8(bgr));
    FrameResult row = to_frame_result(tracked, captured.index, captured.timestamp);
    current_loss = row.success ? 0 : current_loss + 1;
    if (animation)
      animation->push(std::move(row), bgr, source->fps(), captured.captured, csv);
    else
      csv.write(row);
    longest_loss = std::max(longest_loss, current_loss);
    if (!options.overlay.empty() || window) {
      if (bgr.channels() == 1) cv::cvtColor(bgr, bgr, cv::COLOR_GRAY2BGR);
      draw_overlay(bgr, tracked, captured.index);
      if (!options.overlay.empty()) {
        if (!overlay) {
          VideoFileWriter::check_frame_size(options.overlay, bgr.size());  // the user's name in the error
          overlay = std::make_unique<VideoFileWriter>(staged.stage(options.overlay), bgr.size(), source->fps());
        }
        overlay->write(bgr);
      }
      if (window && !handle_window(bgr, animation.get())) break;
    }
    ++frames;
    char detail[64];
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::snprintf(detail, sizeof detail, "%.0f fps, %d lost", frames / std::max(elapsed, 1e-9),
                  tracker.statistics().frames - tracker.statistics().tracked);
    progress.update(captured.index + 1, detail);
  }
  if (stop_requested)
    std::fprintf(stderr, "\nft-track: stopped (Ctrl-C): writing the outputs (Ctrl-C again discards them)\n");
  if (frames == 0)
    throw Error((options.is_camera() ? "camera " + options.camera : options.video.string()) +
                ": no frames could be read");
  // (A paced video skips frames on purpose; a stopped or cut run reads fewer.)
  if (!options.is_camera() && !options.realtime && !stop_requested &&
      (options.max_frames == 0 || frames < options.max_frames))
    warn_if_frames_missing(options.video, frames, source->expected_frames(), "ft-track");
  if (animation) animation->finish(csv);
  csv.close();
  if (overlay) overlay->close();
  staged.commit();
  progress.finish();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  print_summary(tracker, *source, frames, longest_loss, seconds);
  return 0;
}

}  // namespace facetrack::apps
