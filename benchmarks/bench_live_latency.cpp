// The latency of the live output (issue 17): from a frame's capture to its VMC bundle being sent,
// on one thread, for ft-track --camera/--vmc's loop: grey conversion, tracking, live retargeting
// (CalibrationMode::Live, its refinements in the background), the eased live face and the OSC
// bundle sent to a loopback receiver, which must get every one. The frames are decoded first
// and handed over at the video's frame rate, as a camera hands them over (--unpaced: back to
// back). Bars: median <= 5 ms, p99 <= 10 ms.
//
// On a shared machine the wall-clock latency measures the other programs as much as this one, so
// each stage is also timed in this thread's CPU time (what it costs on a core of its own), the
// background refinements in the process's CPU time beyond this thread's, and the load average is
// printed with the figures.
//
//   build/bin/bench_live_latency [--video ../shared/video/talking-face.mp4] [--frames 300]
//                                [--avatar A.glb] [--model M.ftm] [--unpaced]

#include <omp.h>
#include <time.h>

#include <cstdlib>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <opencv2/videoio.hpp>
#include <thread>

#include "cli_options.hpp"
#include "facetrack/core/image.hpp"
#include "facetrack/core/model_file.hpp"
#include "facetrack/live/pacing.hpp"
#include "facetrack/live/vmc.hpp"
#include "facetrack/retarget/animation_prior.hpp"
#include "facetrack/retarget/landmark_model_3d.hpp"
#include "facetrack/retarget/sequence_retargeter.hpp"
#include "facetrack/track/face_model.hpp"
#include "facetrack/track/tracker.hpp"
#include "vmc_receiver.hpp"

using namespace facetrack;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

struct Options {
  fs::path video, avatar, model;
  int frames = 300;
  bool unpaced = false;
};

// CPU time of this thread (or the whole process), milliseconds.
double cpu_milliseconds(clockid_t clock) {
  timespec t{};
  clock_gettime(clock, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}
double thread_cpu() {
  return cpu_milliseconds(CLOCK_THREAD_CPUTIME_ID);
}

std::vector<cv::Mat> read_frames(const Options& o, double& fps) {
  cv::VideoCapture capture(o.video.string());
  if (!capture.isOpened()) throw Error(o.video.string() + ": cannot open the video");
  fps = capture.get(cv::CAP_PROP_FPS) > 0 ? capture.get(cv::CAP_PROP_FPS) : 25.0;
  std::vector<cv::Mat> frames;
  for (cv::Mat bgr; static_cast<int>(frames.size()) < o.frames && capture.read(bgr);) frames.push_back(bgr.clone());
  if (frames.empty()) throw Error(o.video.string() + ": no frames");
  return frames;
}

SequenceRetargeter live_retargeter(const fs::path& avatar_path, const Avatar& avatar) {
  const LandmarkModel3D landmarks = LandmarkModel3D::load(avatar_path.parent_path() / "ibug68_mean_neutral.txt",
                                                          avatar_path.parent_path() / "ibug68_identity_basis.txt");
  SequenceRetargetOptions options;
  options.mode = CalibrationMode::Live;
  return SequenceRetargeter(avatar, landmarks, AnimationPrior::read(ModelFile::load(default_animation_prior_path())),
                            options);
}

int run(const Options& o) {
  omp_set_num_threads(1);
  double fps = 25;
  const std::vector<cv::Mat> frames = read_frames(o, fps);
  const FaceModel model = FaceModel::load(o.model.empty() ? default_model_path() : o.model);
  Tracker tracker(model, TrackerOptions{},
                  head_pose_estimator(model, o.avatar.parent_path() / "ibug68_mean_neutral.txt"));
  const Avatar avatar = load_avatar(o.avatar);
  SequenceRetargeter retargeter = live_retargeter(o.avatar, avatar);
  LiveFaceState face(static_cast<std::size_t>(avatar.num_blendshapes()));
  testing::VmcReceiver receiver;
  VmcOptions vmc;
  vmc.receiver = parse_udp_endpoint(receiver.endpoint());
  VmcSender sender(vmc, avatar.names());

  LatencyHistogram latency, tracking, retargeting, settled;  // settled: after the calibration window
  LatencyHistogram cpu_total, cpu_tracking, cpu_retargeting, cpu_sending, cpu_settled;
  const double process_start = cpu_milliseconds(CLOCK_PROCESS_CPUTIME_ID), thread_start = thread_cpu();
  const auto ms = [](Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); };
  const Clock::time_point start = Clock::now();
  for (std::size_t i = 0; i < frames.size(); ++i) {
    if (!o.unpaced)
      std::this_thread::sleep_until(
          start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(i / fps)));
    const Clock::time_point captured = Clock::now();
    const double cpu_captured = thread_cpu();
    const TrackedFrame tracked = tracker.track(to_gray8(frames[i]));
    const Clock::time_point after_tracking = Clock::now();
    const double cpu_after_tracking = thread_cpu();
    const std::vector<FrameResult> ready = retargeter.push(to_frame_result(tracked, static_cast<int>(i), i / fps));
    const Clock::time_point after_retargeting = Clock::now();
    const double cpu_after_retargeting = thread_cpu();
    for (const FrameResult& row : ready) sender.send(face.update(row));
    const Clock::time_point sent = Clock::now();
    const double cpu_sent = thread_cpu();
    tracking.add(ms(after_tracking - captured));
    retargeting.add(ms(after_retargeting - after_tracking));
    latency.add(ms(sent - captured));
    if (i / fps > NeutralFrameOptions{}.search_seconds + 1) settled.add(ms(sent - captured));
    cpu_tracking.add(cpu_after_tracking - cpu_captured);
    cpu_retargeting.add(cpu_after_retargeting - cpu_after_tracking);
    cpu_sending.add(cpu_sent - cpu_after_retargeting);
    cpu_total.add(cpu_sent - cpu_captured);
    if (i / fps > NeutralFrameOptions{}.search_seconds + 1) cpu_settled.add(cpu_sent - cpu_captured);
  }
  const double background_cpu =
      (cpu_milliseconds(CLOCK_PROCESS_CPUTIME_ID) - process_start) - (thread_cpu() - thread_start);
  receiver.wait_for(frames.size(), std::chrono::milliseconds(2000));
  const double median = latency.quantile(0.5), p99 = latency.quantile(0.99);
  double load[3] = {0, 0, 0};
  getloadavg(load, 3);
  std::printf("bench_live_latency: %zu frames of %s at %s, one thread, %d tracked; load average %.2f (%u cores)\n",
              frames.size(), o.video.string().c_str(), o.unpaced ? "once each, back to back" : "the video's frame rate",
              tracker.statistics().tracked, load[0], std::thread::hardware_concurrency());
  std::printf("  wall clock, capture -> VMC bundle sent: median %.2f ms, p99 %.2f ms, max %.2f ms\n", median, p99,
              latency.max());
  std::printf("    of which tracking: median %.2f ms, p99 %.2f ms; retargeting: median %.2f ms, p99 %.2f ms\n",
              tracking.quantile(0.5), tracking.quantile(0.99), retargeting.quantile(0.5), retargeting.quantile(0.99));
  if (settled.count() > 0)
    std::printf("    after the calibration window (%d frames): median %.2f ms, p99 %.2f ms\n", settled.count(),
                settled.quantile(0.5), settled.quantile(0.99));
  std::printf("  CPU time of the frame's thread, capture -> sent: median %.2f ms, p99 %.2f ms, max %.2f ms\n",
              cpu_total.quantile(0.5), cpu_total.quantile(0.99), cpu_total.max());
  if (cpu_settled.count() > 0)
    std::printf("    after the calibration window: median %.2f ms, p99 %.2f ms\n", cpu_settled.quantile(0.5),
                cpu_settled.quantile(0.99));
  std::printf(
      "    tracking: median %.2f ms, p99 %.2f ms; retargeting: median %.2f ms, p99 %.2f ms; bundle: median "
      "%.3f ms, p99 %.3f ms\n",
      cpu_tracking.quantile(0.5), cpu_tracking.quantile(0.99), cpu_retargeting.quantile(0.5),
      cpu_retargeting.quantile(0.99), cpu_sending.quantile(0.5), cpu_sending.quantile(0.99));
  std::printf(
      "    background (the neutral face's refinements, the receiver): %.1f ms of CPU in all, %.2f ms per frame\n",
      background_cpu, background_cpu / static_cast<double>(frames.size()));
  std::printf("  bundles received by the loopback receiver: %zu of %d sent (%d refused)\n", receiver.bundles().size(),
              sender.statistics().bundles, sender.statistics().send_failures);
  std::printf("  bars (wall clock): median <= 5 ms %s, p99 <= 10 ms %s%s\n", median <= 5 ? "met" : "NOT met",
              p99 <= 10 ? "met" : "NOT met",
              load[0] > 0.5 * std::thread::hardware_concurrency() ? " (the machine is loaded: see the CPU times)" : "");
  return receiver.bundles().size() == frames.size() ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench_live_latency: capture-to-VMC-bundle latency of the live output, one thread"};
  Options o;
  const fs::path data = apps::shared_data_root();
  o.video = data / "video" / "talking-face.mp4";
  o.avatar = data / "avatars" / "ict-face" / "ict-face.glb";
  app.add_option("--video", o.video, "Video whose frames stand in for a camera's")->capture_default_str();
  app.add_option("--frames", o.frames, "How many of its frames")->capture_default_str()->check(CLI::PositiveNumber);
  app.add_option("--avatar", o.avatar, "Avatar (.glb with its landmark files beside it)")->capture_default_str();
  app.add_option("--model", o.model, "Face model (default: the shipped one)");
  app.add_flag("--unpaced", o.unpaced, "Hand the frames over back to back instead of at the frame rate");
  CLI11_PARSE(app, argc, argv);
  try {
    return run(o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_live_latency: error: %s\n", e.what());
    return 1;
  }
}
