// Video tracking benchmark on the demo video: frames tracked, the longest run of failed frames,
// jitter, and the speed of the whole loop (decode, track, write the CSV) on one thread; the
// same for dlib (HOG detection and the 68-point predictor on every frame) as the peer; and how
// fast a face that leaves the picture is found again.
//
//   build/bin/bench_video [--model MODEL] [--video ../shared/video/talking-face.mp4] [--method clm|clm+aam]
//                         [--no-dlib] [--no-profile-views] [--threads N] [--videos N]
//                         [--detection-* / --tracking-* fit options, as ft-track's]

#include <omp.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>
#include <optional>
#include <thread>

#include "cli_options.hpp"
#include "dlib_peer.hpp"
#include "facetrack/core/error.hpp"
#include "facetrack/core/image.hpp"
#include "facetrack/core/landmarks.hpp"
#include "facetrack/core/tracking_csv.hpp"
#include "facetrack/track/face_model.hpp"
#include "facetrack/track/tracker.hpp"

using namespace facetrack;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

// Per frame t with faces at t-1, t and t+1: the mean over the points of
// |x_t - (x_{t-1} + x_{t+1}) / 2|, over the inter-ocular distance at t.
std::vector<double> jitter(const std::vector<Shape2D>& shapes) {
  std::vector<double> out;
  for (std::size_t t = 1; t + 1 < shapes.size(); ++t) {
    if (shapes[t - 1].rows() == 0 || shapes[t].rows() == 0 || shapes[t + 1].rows() == 0) continue;
    const Shape2D mid = 0.5 * (shapes[t - 1] + shapes[t + 1]);
    out.push_back(mean_point_error(shapes[t], mid) / ibug68::inter_ocular_distance(shapes[t]));
  }
  return out;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

int longest_gap(const std::vector<Shape2D>& shapes) {
  int longest = 0, run = 0;
  for (const auto& s : shapes) {
    run = s.rows() == 0 ? run + 1 : 0;
    longest = std::max(longest, run);
  }
  return longest;
}

struct Run {
  std::vector<Shape2D> shapes;  // empty where no face
  double seconds = 0.0;
};

Run run_facetrack(const FaceModel& model, const TrackerOptions& options, const HeadPoseEstimator& pose,
                  const fs::path& video, int max_frames, TrackerStatistics& stats) {
  cv::VideoCapture capture(video.string(), cv::CAP_FFMPEG);
  if (!capture.isOpened()) throw Error(video.string() + ": cannot open");
  Tracker tracker(model, options, pose);
  static std::atomic<int> runs_started{0};
  const fs::path csv_path =
      fs::temp_directory_path() / ("bench_video_facetrack_" + std::to_string(runs_started++) + ".csv");
  TrackingCsvWriter csv(csv_path);
  Run run;
  cv::Mat bgr;
  const auto start = Clock::now();
  for (int frame = 0; (max_frames == 0 || frame < max_frames) && capture.read(bgr); ++frame) {
    const TrackedFrame tracked = tracker.track(to_gray8(bgr));
    FrameResult row = to_frame_result(tracked, frame, frame / 24.0);
    csv.write(row);
    run.shapes.push_back(tracked.shape);
  }
  csv.close();
  run.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  fs::remove(csv_path);
  stats = tracker.statistics();
  return run;
}

Run run_dlib(const fs::path& video, int max_frames, int upsample) {
  cv::VideoCapture capture(video.string(), cv::CAP_FFMPEG);
  if (!capture.isOpened()) throw Error(video.string() + ": cannot open");
  const dlib::shape_predictor predictor =
      peer::load_shape_predictor("/usr/share/dlib/shape_predictor_68_face_landmarks.dat");
  dlib::frontal_face_detector detector = dlib::get_frontal_face_detector();
  Run run;
  cv::Mat bgr;
  const auto start = Clock::now();
  for (int frame = 0; (max_frames == 0 || frame < max_frames) && capture.read(bgr); ++frame) {
    const peer::RgbImage rgb = peer::to_rgb(bgr);
    const auto face = peer::detect_largest_face(detector, rgb, upsample);
    run.shapes.push_back(face ? peer::to_shape(predictor(rgb, face->box)) : Shape2D());
  }
  run.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return run;
}

void report(const char* name, const Run& run, int threads = 1) {
  const auto j = jitter(run.shapes);
  const auto tracked =
      std::count_if(run.shapes.begin(), run.shapes.end(), [](const Shape2D& s) { return s.rows() > 0; });
  double mean = 0;
  for (double v : j) mean += v / std::max<std::size_t>(1, j.size());
  std::printf(
      "%-10s frames %zu  with a face %.2f%%  longest failure run %d  jitter median %.3f%% mean %.3f%% of IOD  "
      "%.0f fps (%.2f ms per frame, %d thread%s, decode included)\n",
      name, run.shapes.size(), 100.0 * tracked / std::max<std::size_t>(1, run.shapes.size()), longest_gap(run.shapes),
      100 * median(j), 100 * mean, run.shapes.size() / run.seconds,
      1000 * run.seconds / std::max<std::size_t>(1, run.shapes.size()), threads, threads == 1 ? "" : "s");
}

// The face leaves the picture: how many frames after a gap of `gap` blank frames, inserted after frame `at`, the
// tracker finds the face again: -1 when not within 50 frames, nullopt when the video is too short for the test.
std::optional<int> recovery_frames(const FaceModel& model, const TrackerOptions& options, const fs::path& video, int at,
                                   int gap) {
  cv::VideoCapture capture(video.string(), cv::CAP_FFMPEG);
  Tracker tracker(model, options);
  cv::Mat bgr;
  for (int frame = 0; frame < at; ++frame) {
    if (!capture.read(bgr)) return std::nullopt;
    tracker.track(to_gray8(bgr));
  }
  const cv::Mat blank(bgr.size(), CV_8U, cv::Scalar(128));
  for (int k = 0; k < gap; ++k) tracker.track(blank);
  for (int k = 0; k < 50; ++k) {
    if (!capture.read(bgr)) return std::nullopt;
    if (tracker.track(to_gray8(bgr)).success()) return k;
  }
  return -1;
}

struct BenchOptions {
  fs::path model_path, video, landmarks_3d;
  int max_frames = 0, dlib_upsample = 0;
  bool no_dlib = false, no_profile_views = false;
  int fit_threads = 1, videos = 1;
  TrackerOptions tracker;  // the library's defaults, as ft-track's
};

void add_bench_options(CLI::App& app, BenchOptions& bench) {
  app.add_option("--model", bench.model_path, "Model file (default: the shipped model)");
  app.add_option("--video", bench.video, "The video to track")->capture_default_str();
  app.add_option("--landmarks-3d", bench.landmarks_3d,
                 "3D landmarks of a mean head, for the head pose and the profile views (as ft-track)")
      ->capture_default_str();
  app.add_option("--max-frames", bench.max_frames, "Track at most this many frames (0: all)")->capture_default_str();
  app.add_option("--dlib-upsample", bench.dlib_upsample,
                 "pyramid_up steps before dlib's detector (the demo video's face "
                 "is large enough without)")
      ->capture_default_str();
  app.add_flag("--no-dlib", bench.no_dlib, "Skip the peer");
  app.add_flag("--no-profile-views", bench.no_profile_views, "Frontal patch experts only");
  apps::add_own_texture_options(app, bench.tracker);
  app.add_option("--threads", bench.fit_threads,
                 "OpenMP threads within each fit (over the landmarks); 1 is the reference")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  app.add_option("--videos", bench.videos,
                 "Also track this many copies of the video at once (one Tracker each, one shared model, one "
                 "thread each) and report the total frames per second")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
}

// --method and --texture-descent set both fits (a given --detection-* or --tracking-* option is
// overridden by them).
struct BothFits {
  FitMethod method = TrackerOptions{}.tracking_fit.method;
  TextureDescent texture_descent = TrackerOptions{}.tracking_fit.texture_descent;
  CLI::Option* method_option = nullptr;
  CLI::Option* descent_option = nullptr;

  void add(CLI::App& app) {
    method_option =
        apps::add_choice_option(app, "--method", method, "Fit objective of both the detection and the tracking fits");
    descent_option =
        apps::add_choice_option(app, "--texture-descent", texture_descent, "Both fits: clm+aam's texture step");
  }
  void apply(TrackerOptions& tracker) const {
    if (method_option->count() > 0) tracker.detection_fit.method = tracker.tracking_fit.method = method;
    if (descent_option->count() > 0)
      tracker.detection_fit.texture_descent = tracker.tracking_fit.texture_descent = texture_descent;
  }
};

// Several videos at once: the models are immutable and shared, each thread has its own Tracker
// (all per-video state).
void run_several_videos(const FaceModel& model, const BenchOptions& bench, const HeadPoseEstimator& pose) {
  std::vector<Run> runs(static_cast<std::size_t>(bench.videos));
  std::vector<TrackerStatistics> run_stats(static_cast<std::size_t>(bench.videos));
  TrackerOptions single = bench.tracker;
  single.detection_fit.parallel = single.tracking_fit.parallel = false;
  const auto start = Clock::now();
  std::vector<std::thread> threads;
  for (int v = 0; v < bench.videos; ++v)
    threads.emplace_back([&, v] {
      runs[static_cast<std::size_t>(v)] =
          run_facetrack(model, single, pose, bench.video, bench.max_frames, run_stats[static_cast<std::size_t>(v)]);
    });
  for (auto& t : threads) t.join();
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  std::size_t frames = 0;
  for (const auto& r : runs) frames += r.shapes.size();
  std::printf("%d videos at once (one thread each): %zu frames in %.1f s, %.0f fps in total\n", bench.videos, frames,
              seconds, frames / seconds);
}

// Re-detection after the face is gone: a separate run over the first 1,000 frames (not limited
// by --max-frames), then blank frames, then the video again.
void report_recovery(const FaceModel& model, const BenchOptions& bench) {
  for (int gap : {5, 30}) {
    const std::optional<int> k = recovery_frames(model, bench.tracker, bench.video, 1000, gap);
    if (!k)
      std::printf("face gone for %d blank frames after frame 1000: not measured (the video is too short)\n", gap);
    else if (*k < 0)
      std::printf("face gone for %d blank frames after frame 1000: not found again within 50 frames\n", gap);
    else
      std::printf("face gone for %d blank frames after frame 1000: found again %d frames after its return\n", gap, *k);
  }
}

void run_benchmark(BenchOptions& bench) {
  bench.tracker.validate();
  omp_set_num_threads(bench.fit_threads);
  cv::setNumThreads(1);
  const FaceModel model = FaceModel::load(bench.model_path.empty() ? default_model_path() : bench.model_path);
  const HeadPoseEstimator pose = HeadPoseEstimator::load_landmarks_3d(bench.landmarks_3d);
  bench.tracker.profile_views = !bench.no_profile_views;
  bench.tracker.detection_fit.parallel = bench.tracker.tracking_fit.parallel = bench.fit_threads > 1;
  TrackerStatistics stats;
  const Run ours = run_facetrack(model, bench.tracker, pose, bench.video, bench.max_frames, stats);
  report("facetrack", ours, bench.fit_threads);
  std::printf(
      "           re-detections %d (%d near the lost face), detector runs %d, frames in a profile view %d, hard cuts %d\n",
      stats.redetections, stats.local_redetections, stats.detector_runs, stats.profile_frames, stats.cuts);
  if (bench.videos > 1) run_several_videos(model, bench, pose);
  report_recovery(model, bench);
  if (!bench.no_dlib) {
    const Run peer = run_dlib(bench.video, bench.max_frames, bench.dlib_upsample);
    report("dlib", peer);
    std::printf("speed ratio facetrack / dlib: %.1fx\n",
                (ours.shapes.size() / ours.seconds) / (peer.shapes.size() / peer.seconds));
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench_video: tracking quality and speed on a video, against dlib"};
  const fs::path data = apps::shared_data_root();
  BenchOptions bench;
  bench.video = data / "video" / "talking-face.mp4";
  bench.landmarks_3d = data / "avatars" / "ict-face" / "ibug68_mean_neutral.txt";
  add_bench_options(app, bench);
  BothFits both;
  both.add(app);
  apps::add_fit_options(*app.add_option_group("Fit after a detection"), bench.tracker.detection_fit,
                        {"detection-", "Fit after a detection", true, true});
  apps::add_fit_options(*app.add_option_group("Fit from the previous frame"), bench.tracker.tracking_fit,
                        {"tracking-", "Fit from the previous frame", true, true});
  CLI11_PARSE(app, argc, argv);
  try {
    both.apply(bench.tracker);
    run_benchmark(bench);
  } catch (const Error& e) {
    std::fprintf(stderr, "bench_video: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
