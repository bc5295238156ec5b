#include "retarget_csv.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <opencv2/videoio.hpp>

#include "app_common.hpp"
#include "facetrack/core/error.hpp"
#include "facetrack/core/model_file.hpp"
#include "facetrack/core/tracking_csv.hpp"
#include "facetrack/live/livelink_csv.hpp"
#include "facetrack/retarget/animation_prior.hpp"
#include "facetrack/retarget/avatar.hpp"
#include "facetrack/retarget/gltf_animation.hpp"
#include "facetrack/retarget/landmark_model_3d.hpp"
#include "facetrack/retarget/sequence_timeline.hpp"
#include "facetrack/track/face_model.hpp"
#include "side_by_side.hpp"
#include "staged_outputs.hpp"
#include "video_files.hpp"

namespace fs = std::filesystem;

namespace facetrack::apps {

namespace {

// Runs `step`; an Error it throws is about the input CSV, so it is named first.
template <typename Step>
auto about_input(const fs::path& csv, Step&& step) {
  try {
    return step();
  } catch (const Error& e) {
    throw Error(csv.string() + ": " + e.what());
  }
}

void check_usage(RetargetToolOptions& o) {
  if (o.out_csv.empty() && o.out_render.empty() && o.out_gltf.empty() && o.out_livelink.empty())
    throw UsageError("nothing to write: give --csv, --render, --gltf and/or --livelink-csv");
  if (!o.video.empty() && o.out_render.empty()) throw UsageError("--video is only used with --render");
  if (!(o.fps >= 0 && o.fps <= 1000)) throw UsageError("--fps must be in [0, 1000] (0: from the CSV or the video)");
  if (o.panel_height != 0 && !(o.panel_height >= 16 && o.panel_height <= 4320))
    throw UsageError("--render-height must be in [16, 4320] pixels (0: the video's)");
  if (o.include_gaze) {
    auto& excluded = o.sequence.retarget.excluded_prefixes;
    excluded.erase(std::remove(excluded.begin(), excluded.end(), "eyeLook"), excluded.end());
  }
  if (o.no_prior) o.sequence.retarget.prior_weight = 0;
  validate_usage(o.sequence, o.live_face);
  if (o.no_prior && !o.prior.empty()) throw UsageError("--prior and --no-prior contradict each other");
}

void check_files(const RetargetToolOptions& o) {
  std::vector<NamedFile> inputs{{"--landmarks", o.landmarks_csv},
                                {"--avatar-landmarks", o.avatar_landmarks},
                                {"--landmark-mean", o.landmark_mean},
                                {"--landmark-basis", o.landmark_basis},
                                {"--prior", o.prior},
                                {"--video", o.video}};
  for (auto& input : avatar_inputs("--avatar", o.avatar)) inputs.push_back(std::move(input));
  check_outputs(
      inputs,
      {{"--csv", o.out_csv}, {"--render", o.out_render}, {"--gltf", o.out_gltf}, {"--livelink-csv", o.out_livelink}});
  if (!o.out_render.empty()) VideoFileWriter::check_name(o.out_render);
}

// The user's neutral face K0, the key shapes, and every frame's coefficients.
std::vector<FrameResult> retarget_frames(const RetargetToolOptions& o, const Avatar& avatar,
                                         const std::vector<FrameResult>& frames, SequenceRetargetStatistics& stats) {
  const LandmarkModel3D model = LandmarkModel3D::load(
      o.landmark_mean.empty() ? beside_avatar(o.avatar, "ibug68_mean_neutral.txt") : o.landmark_mean,
      o.landmark_basis.empty() ? beside_avatar(o.avatar, "ibug68_identity_basis.txt") : o.landmark_basis);
  AnimationPrior prior;
  if (o.sequence.retarget.prior_weight > 0) {
    prior = AnimationPrior::read(ModelFile::load(o.prior.empty() ? default_animation_prior_path() : o.prior));
    std::fprintf(stderr, "prior: %s\n", prior.description().c_str());
  }
  SequenceRetargeter retargeter(avatar, model, prior, o.sequence);
  std::vector<FrameResult> output;
  Progress progress("retargeting", static_cast<int>(frames.size()));
  const auto keep = [&](std::vector<FrameResult> ready) {
    for (auto& f : ready) output.push_back(std::move(f));
    progress.update(static_cast<int>(output.size()));
  };
  about_input(o.landmarks_csv, [&] {
    for (const auto& frame : frames) keep(retargeter.push(frame));
    keep(retargeter.finish());
    return 0;
  });
  progress.finish();
  std::fprintf(stderr, "neutral: %s; solved %d of %d blendshapes (the others are written as 0)\n",
               retargeter.calibration_report().c_str(), retargeter.num_solved(), avatar.num_blendshapes());
  stats = retargeter.statistics();
  return output;
}

// The side-by-side video, to `path` (o.out_render's staging name): the tracked video's frames, or
// (without --video) the landmarks on black in a canvas that holds them all, one frame per frame
// number (`drawn` of them).
void render_video(const fs::path& path, const RetargetToolOptions& o, const Avatar& avatar,
                  const std::vector<FrameResult>& output, cv::VideoCapture& capture, double frame_rate, int drawn) {
  double video_fps = frame_rate;
  cv::Size size;
  if (capture.isOpened()) {
    size = cv::Size(static_cast<int>(capture.get(cv::CAP_PROP_FRAME_WIDTH)),
                    static_cast<int>(capture.get(cv::CAP_PROP_FRAME_HEIGHT)));
    const double v = capture.get(cv::CAP_PROP_FPS);
    if (v > 0 && o.fps <= 0) video_fps = v;
  } else {
    double max_x = 1, max_y = 1;
    for (const auto& f : output)
      if (f.success) {
        max_x = std::max(max_x, f.shape.col(0).maxCoeff());
        max_y = std::max(max_y, f.shape.col(1).maxCoeff());
      }
    size = cv::Size(static_cast<int>(std::ceil(max_x * 1.1)) / 2 * 2, static_cast<int>(std::ceil(max_y * 1.1)) / 2 * 2);
  }
  if (size.width <= 0 || size.height <= 0) throw Error(o.video.string() + ": the video has no frame size");
  SideBySideWriter::check_frame_size(o.out_render, size, o.panel_height);  // the user's name, not `path`'s
  SideBySideWriter writer(path, avatar, size, video_fps, o.panel_height, o.render);
  std::map<int, const FrameResult*> by_frame;
  for (const auto& f : output) by_frame[f.frame] = &f;
  const int last_frame = output.back().frame;
  Progress progress("rendering", last_frame + 1);
  for (int index = 0;; ++index) {
    cv::Mat frame;
    if (capture.isOpened()) {
      if (!capture.read(frame) || frame.empty()) break;
    } else {
      if (index >= drawn) break;
      frame = cv::Mat(size, CV_8UC3, cv::Scalar(0, 0, 0));
    }
    const auto it = by_frame.find(index);
    writer.write(frame, it == by_frame.end() ? nullptr : it->second);
    progress.update(std::min(index + 1, last_frame + 1));
  }
  writer.close();
  progress.finish();
}

void print_summary(const RetargetToolOptions& o, const std::vector<FrameResult>& output,
                   const SequenceRetargetStatistics& stats) {
  const auto count = [&](bool (*test)(const FrameResult&)) {
    return static_cast<int>(std::count_if(output.begin(), output.end(), test));
  };
  std::printf("%d frames: %d retargeted, %d not tracked, %d solves failed; mean reprojection RMS %.2f px\n",
              static_cast<int>(output.size()), count(&has_coefficients),
              count([](const FrameResult& f) { return !f.success; }), stats.failed_solves, stats.rms_error);
  if (!o.out_csv.empty()) std::printf("coefficients written to %s\n", o.out_csv.string().c_str());
  if (!o.out_gltf.empty()) std::printf("animated avatar written to %s\n", o.out_gltf.string().c_str());
  if (!o.out_render.empty()) std::printf("side-by-side video written to %s\n", o.out_render.string().c_str());
  if (!o.out_livelink.empty()) std::printf("Live Link Face CSV written to %s\n", o.out_livelink.string().c_str());
}

}  // namespace

int retarget_tracking_csv(RetargetToolOptions o) {
  check_usage(o);
  check_files(o);
  // The tracked video, opened before the (long) retargeting so that a bad file is refused first.
  cv::VideoCapture capture = o.video.empty() ? cv::VideoCapture() : open_video_file(o.video);
  TrackingCsv input = read_tracking_csv(o.landmarks_csv);
  if (input.frames.empty()) throw Error(o.landmarks_csv.string() + ": no frames");
  SequenceTimelineOptions timeline;
  if (o.fps > 0) timeline.fps = o.fps;
  const SequenceTiming timing =
      about_input(o.landmarks_csv, [&] { return choose_frame_times(input.frames, timeline); });
  if (timing.source == TimestampSource::FrameRate)
    std::fprintf(stderr, "ft-retarget: the CSV's timestamps %s, so frame / %g fps is used\n", timing.reason.c_str(),
                 timeline.fps);
  // Without a video the rendered frames are the CSV's frame numbers: a jump is refused now.
  const int drawn = o.out_render.empty() || capture.isOpened()
                        ? 0
                        : about_input(o.landmarks_csv, [&] { return drawn_frame_count(input.frames, timeline); });
  const Avatar avatar = load_avatar(o.avatar, o.avatar_landmarks);
  std::fprintf(stderr, "avatar: %s, %d vertices, %d blendshapes\n", avatar.source().c_str(), avatar.num_vertices(),
               avatar.num_blendshapes());
  SequenceRetargetStatistics stats;
  const std::vector<FrameResult> output = retarget_frames(o, avatar, input.frames, stats);

  // Every output is written in full before any replaces its old file.
  StagedOutputs staged;
  if (!o.out_csv.empty()) {
    TrackingCsvWriter writer(staged.stage(o.out_csv), avatar.names());
    for (const auto& frame : output) writer.write(frame);
    writer.close();
  }
  if (!o.out_gltf.empty()) {
    const MorphAnimation animation =
        about_input(o.landmarks_csv, [&] { return keyframe_animation(output, avatar.names()); });
    GltfExportOptions gltf;
    gltf.head_node = o.gltf_head_node;
    if (is_gltf_file(o.avatar)) gltf.avatar_file = o.avatar;
    write_gltf_animation(staged.stage(o.out_gltf), avatar, animation, gltf);
  }
  if (!o.out_livelink.empty()) {
    LiveLinkCsvWriter writer(staged.stage(o.out_livelink), avatar.names());
    LiveFaceState face(avatar.names().size(), o.live_face);
    for (const auto& frame : output) writer.write(face.update(frame));
    writer.close();
  }
  if (!o.out_render.empty()) render_video(staged.stage(o.out_render), o, avatar, output, capture, timeline.fps, drawn);
  staged.commit();
  print_summary(o, output, stats);
  return 0;
}

}  // namespace facetrack::apps
