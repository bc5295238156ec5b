// Micro-benchmarks (Google Benchmark) of the stages of tracking one frame of the demo video,
// so that a regression in one stage shows up by itself (docs/results.md, "Speed"): decode, grey
// conversion, the warp into the reference frame, the patch channels and the texture image,
// the response maps, one normalised cross-correlation, the texture term's linearisation, the
// head pose, a CSV row, and whole fits (the tracking fit from the previous frame, the fit from
// a detection) and Tracker::track.
//
//   build/bin/bench_stages [--benchmark_filter=REGEX] [--benchmark_repetitions=N]
//
// The state is a real one: the first frames of ../shared/video/talking-face.mp4 (or
// $FACETRACK_DATA/video/...) tracked with the shipped model. One thread (OpenMP and OpenCV).

#include <benchmark/benchmark.h>
#include <omp.h>

#include <cstdio>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>
#include <random>

#include "cli_options.hpp"
#include "cross_correlation.hpp"
#include "facetrack/core/error.hpp"
#include "facetrack/core/image.hpp"
#include "facetrack/core/tracking_csv.hpp"
#include "facetrack/fit/fitter.hpp"
#include "facetrack/track/face_detector.hpp"
#include "facetrack/track/face_model.hpp"
#include "facetrack/track/tracker.hpp"
#include "texture_term.hpp"

using namespace facetrack;
namespace fs = std::filesystem;

namespace {

constexpr int kWarmUpFrames = 50;  // tracked before the state is taken
constexpr int kCycleFrames = 100;  // the frames BM_TrackFrame cycles through

fs::path demo_video() {
  return apps::shared_data_root() / "video" / "talking-face.mp4";
}

// The shipped model, the demo video's frames, and the tracker's state after kWarmUpFrames.
struct Scene {
  FaceModel model;
  HeadPoseEstimator head_pose;
  std::vector<cv::Mat> bgr, grey;  // kWarmUpFrames + kCycleFrames frames
  FitResult previous;              // the fit of frame kWarmUpFrames - 1
  cv::Mat frame_grey;              // frame kWarmUpFrames
  int finest_scale = 0;
  SimilarityTransform image_to_frame;  // the finest scale's, at the previous fit's pose
  cv::Mat warped;
  std::vector<cv::Mat> channels;
  Shape2D frame_shape;  // the previous fit's landmarks in the reference frame
};

const Scene& scene() {
  static const Scene s = [] {
    omp_set_num_threads(1);
    cv::setNumThreads(1);
    Scene out;
    out.model = FaceModel::load(default_model_path());
    out.head_pose = head_pose_estimator(out.model);
    cv::VideoCapture capture(demo_video().string());
    if (!capture.isOpened()) throw Error(demo_video().string() + ": cannot open the demo video");
    cv::Mat frame;
    while (static_cast<int>(out.bgr.size()) < kWarmUpFrames + kCycleFrames && capture.read(frame)) {
      out.bgr.push_back(frame.clone());
      out.grey.push_back(to_gray8(frame));
    }
    if (static_cast<int>(out.bgr.size()) < kWarmUpFrames + kCycleFrames)
      throw Error(demo_video().string() + ": fewer frames than the benchmark needs");
    const TrackerOptions options;
    Tracker tracker(out.model, options, out.head_pose);
    for (int t = 0; t < kWarmUpFrames; ++t) {
      const TrackedFrame tracked = tracker.track(out.grey[static_cast<std::size_t>(t)]);
      if (!tracked.success()) throw Error("bench_stages: the demo video's face was lost while warming up");
      out.previous.params = tracked.params;
      out.previous.shape = tracked.shape;
    }
    out.frame_grey = out.grey[kWarmUpFrames];
    out.finest_scale = out.model.patches.num_scales() - 1;
    const ReferenceFrame& reference = out.model.patches.scale(out.finest_scale).frame;
    out.image_to_frame = reference.image_to_frame(out.previous.params.pose);
    out.warped = reference.warp(out.frame_grey, out.image_to_frame);
    out.channels = patch_channels(out.warped, out.model.patches.num_channels());
    out.frame_shape = out.image_to_frame.apply(out.previous.shape);
    return out;
  }();
  return s;
}

void BM_Decode(benchmark::State& state) {
  cv::VideoCapture capture(demo_video().string());
  cv::Mat frame;
  for (auto _ : state) {
    if (!capture.read(frame)) {
      state.PauseTiming();
      capture.open(demo_video().string());
      state.ResumeTiming();
      capture.read(frame);
    }
    benchmark::DoNotOptimize(frame.data);
  }
}
BENCHMARK(BM_Decode);

void BM_GreyConversion(benchmark::State& state) {
  const cv::Mat& bgr = scene().bgr[kWarmUpFrames];
  for (auto _ : state) benchmark::DoNotOptimize(to_gray8(bgr).data);
}
BENCHMARK(BM_GreyConversion);

void BM_Warp(benchmark::State& state) {
  const Scene& s = scene();
  const ReferenceFrame& reference = s.model.patches.scale(s.finest_scale).frame;
  for (auto _ : state) benchmark::DoNotOptimize(reference.warp(s.frame_grey, s.image_to_frame).data);
}
BENCHMARK(BM_Warp);

void BM_PatchChannels(benchmark::State& state) {
  const Scene& s = scene();
  for (auto _ : state) benchmark::DoNotOptimize(patch_channels(s.warped, s.model.patches.num_channels()).data());
}
BENCHMARK(BM_PatchChannels);

void BM_TextureImage(benchmark::State& state) {
  const Scene& s = scene();
  for (auto _ : state) benchmark::DoNotOptimize(detail::make_texture_image(s.warped).grey.data);
}
BENCHMARK(BM_TextureImage);

// All 68 landmarks' response maps at the previous fit's landmarks; the argument is the window
// (7: the tracking fit's; 1: the confidence's one-pixel maps).
void BM_ResponseMaps(benchmark::State& state) {
  const Scene& s = scene();
  const int window = static_cast<int>(state.range(0));
  for (auto _ : state)
    for (int i = 0; i < s.model.patches.num_landmarks(); ++i)
      benchmark::DoNotOptimize(
          s.model.patches.response(s.channels, s.finest_scale, i, s.frame_shape.row(i).transpose(), window, 1.0)
              .probability.data);
}
BENCHMARK(BM_ResponseMaps)->Arg(7)->Arg(5)->Arg(1);

void BM_NormalisedCrossCorrelation(benchmark::State& state) {
  const Scene& s = scene();
  const int window = static_cast<int>(state.range(0));
  const cv::Mat& templ = s.model.patches.scale(s.finest_scale).experts.front().weights.front();
  const int side = window + templ.rows - 1;
  const cv::Mat region = s.channels.front()(cv::Rect(10, 10, side, side)).clone();
  cv::Mat out;
  for (auto _ : state) {
    detail::normalised_cross_correlation(region, templ, out);
    benchmark::DoNotOptimize(out.data);
  }
}
BENCHMARK(BM_NormalisedCrossCorrelation)->Arg(7)->Arg(1);

// The project-out texture term at the previous fit's landmarks, with a Jacobian of the tracking
// fit's size (pose and shape parameters: its values do not change the work).
void BM_TextureLinearise(benchmark::State& state) {
  const Scene& s = scene();
  const TextureModel* texture = s.model.texture_or_null();
  if (!texture) {
    state.SkipWithError("the shipped model has no texture model");
    return;
  }
  const detail::TextureTerm term(*texture);
  const detail::TextureImage image = detail::make_texture_image(s.warped);
  std::mt19937 random(1);
  std::normal_distribution<double> normal;
  Eigen::MatrixXd jacobian(2 * s.model.shape.num_points(), 4 + s.model.shape.num_modes());
  for (Eigen::Index k = 0; k < jacobian.size(); ++k) jacobian.data()[k] = normal(random);
  for (auto _ : state)
    benchmark::DoNotOptimize(term.linearise(image, s.frame_shape, jacobian, jacobian.cols()).hessian.data());
}
BENCHMARK(BM_TextureLinearise);

void BM_HeadPose(benchmark::State& state) {
  const Scene& s = scene();
  for (auto _ : state) benchmark::DoNotOptimize(s.head_pose.estimate(s.previous.shape).scale);
}
BENCHMARK(BM_HeadPose);

void BM_CsvRow(benchmark::State& state) {
  const Scene& s = scene();
  const fs::path path = fs::temp_directory_path() / ("bench_stages-" + std::to_string(std::random_device{}()) + ".csv");
  TrackedFrame tracked;
  tracked.status = TrackStatus::Tracked;
  tracked.shape = s.previous.shape;
  tracked.head_pose = s.head_pose.estimate(s.previous.shape);
  const FrameResult row = to_frame_result(tracked, 1234, 51.416667);
  {
    TrackingCsvWriter csv(path);
    for (auto _ : state) csv.write(row);
  }  // not closed: the temporary file is removed
}
BENCHMARK(BM_CsvRow);

// The tracking fit of frame kWarmUpFrames from the previous frame's fit (what Tracker::track
// does on a tracked frame, without the motion prediction and the head pose).
void BM_TrackingFit(benchmark::State& state) {
  const Scene& s = scene();
  const Fitter fitter(s.model.shape, s.model.patches, s.model.texture_or_null(), s.model.texture_regressor_or_null(),
                      TrackerOptions{}.tracking_fit);
  for (auto _ : state) benchmark::DoNotOptimize(fitter.fit(s.frame_grey, s.previous.params).confidence);
}
BENCHMARK(BM_TrackingFit)->Unit(benchmark::kMicrosecond);

// The fit from a detection (the face detector's box, the start regressor's start), with the
// Tracker's detection-fit options; the detector itself is not timed.
void BM_FitFromDetection(benchmark::State& state) {
  const Scene& s = scene();
  FaceDetector detector{FaceDetectorOptions{}};
  const auto detections = detector.detect(s.frame_grey);
  if (detections.empty()) {
    state.SkipWithError("no face detected in the benchmark's frame");
    return;
  }
  const ShapeParameters start = initial_estimate(s.model, s.frame_grey, detections.front());
  const Fitter fitter(s.model.shape, s.model.patches, s.model.texture_or_null(), s.model.texture_regressor_or_null(),
                      TrackerOptions{}.detection_fit);
  for (auto _ : state) benchmark::DoNotOptimize(fitter.fit(s.frame_grey, start).confidence);
}
BENCHMARK(BM_FitFromDetection)->Unit(benchmark::kMicrosecond);

// Tracker::track over kCycleFrames frames of the video (following the face; at the cycle's
// wrap-around the jump back is followed or re-detected like any fast motion).
void BM_TrackFrame(benchmark::State& state) {
  const Scene& s = scene();
  Tracker tracker(s.model, TrackerOptions{}, s.head_pose);
  std::size_t t = kWarmUpFrames;
  for (auto _ : state) {
    benchmark::DoNotOptimize(tracker.track(s.grey[t]).confidence);
    t = t + 1 < s.grey.size() ? t + 1 : kWarmUpFrames;
  }
  state.counters["lost"] = tracker.statistics().frames - tracker.statistics().tracked;
}
BENCHMARK(BM_TrackFrame)->Unit(benchmark::kMicrosecond);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 2;
  try {
    scene();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_stages: %s\n", e.what());
    return 1;
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
