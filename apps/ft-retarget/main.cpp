// ft-retarget: blendshape coefficients for an avatar from tracked 68-point landmarks (a tracking
// CSV from ft-track or any tool), as a CSV, a side-by-side video and/or an animated glTF.

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <opencv2/videoio.hpp>

#include "app_common.hpp"
#include "retarget_options.hpp"
#include "facetrack/core/error.hpp"
#include "facetrack/core/model_file.hpp"
#include "facetrack/core/tracking_csv.hpp"
#include "facetrack/retarget/animation_prior.hpp"
#include "facetrack/retarget/avatar.hpp"
#include "facetrack/retarget/avatar_render.hpp"
#include "facetrack/retarget/gltf_animation.hpp"
#include "facetrack/retarget/landmark_model_3d.hpp"
#include "facetrack/retarget/retargeter.hpp"
#include "facetrack/retarget/sequence_retargeter.hpp"
#include "facetrack/track/face_model.hpp"
#include "side_by_side.hpp"
#include "video_files.hpp"

using namespace facetrack;
using facetrack::apps::SideBySideWriter;
namespace fs = std::filesystem;

int main(int argc, char** argv) {
  CLI::App app{
      "ft-retarget: blendshape coefficients for an avatar from tracked landmarks (a tracking CSV), written as a CSV, "
      "a side-by-side video and/or an animated glTF"};
  fs::path landmarks_csv, avatar_path = apps::shared_data_root() / "avatars" / "ict-face" / "ict-face.glb";
  fs::path avatar_landmarks, mean_file, basis_file, prior_path;
  fs::path out_csv, out_render, video, out_gltf;
  bool no_prior = false, include_gaze = false;
  double fps = 0;
  SequenceRetargetOptions sequence;  // the options below bind straight to its fields
  RenderOptions render_options;
  int panel_height = 0;

  app.add_option("--landmarks", landmarks_csv, "Tracking CSV (ft-track's format, docs/retargeting.md)")->required();
  app.add_option("--avatar", avatar_path, "Avatar: a .glb/.gltf with named morph targets, or an OBJ folder")
      ->capture_default_str();
  app.add_option("--avatar-landmarks", avatar_landmarks,
                 "The avatar's 68 landmark vertex indices (default: landmarks_ibug68.txt beside the avatar)");
  app.add_option("--landmark-mean", mean_file,
                 "3D landmark model mean (default: ibug68_mean_neutral.txt beside the avatar)");
  app.add_option("--landmark-basis", basis_file,
                 "3D landmark model identity basis (default: ibug68_identity_basis.txt beside the avatar)");
  app.add_option("--prior", prior_path, "Animation prior (.ftm, made by ft-train-prior; default: the shipped one)");
  app.add_flag("--no-prior", no_prior, "Solve without the animation prior (w1 = 0)");
  app.add_option("--csv", out_csv, "Write the tracking CSV with one coefficient column per blendshape");
  app.add_option("--render", out_render, "Write a side-by-side video (mp4v): input with landmarks | avatar");
  app.add_option("--video", video, "The tracked video, for --render (without it the landmarks are drawn on black)");
  app.add_option("--gltf", out_gltf, "Write the avatar with the animation as glTF morph-weight keyframes (.glb)");
  app.add_option("--fps", fps, "Frame rate when the CSV has no timestamps, and of --render without --video")
      ->capture_default_str();
  apps::add_retarget_options(app, sequence, "Animation");
  app.add_flag("--include-gaze", include_gaze,
               "Also solve the eye-gaze shapes: removes eyeLook from --exclude-shapes (barely observable from 68 "
               "landmarks)");
  app.add_option("--render-height", panel_height, "Height of each --render panel (default: the video's)");
  return apps::run_tool("ft-retarget", app, argc, argv, [&] {
    if (out_csv.empty() && out_render.empty() && out_gltf.empty())
      throw apps::UsageError("nothing to write: give --csv, --render and/or --gltf");
    if (!video.empty() && out_render.empty()) throw apps::UsageError("--video is only used with --render");
    if (!(fps >= 0 && fps <= 1000)) throw apps::UsageError("--fps must be in [0, 1000] (0: from the CSV or the video)");
    if (panel_height != 0 && !(panel_height >= 16 && panel_height <= 4320))
      throw apps::UsageError("--render-height must be in [16, 4320] pixels (0: the video's)");
    if (include_gaze) {
      auto& excluded = sequence.retarget.excluded_prefixes;
      excluded.erase(std::remove(excluded.begin(), excluded.end(), "eyeLook"), excluded.end());
    }
    if (no_prior) sequence.retarget.prior_weight = 0;
    apps::validate_usage(sequence);
    if (no_prior && !prior_path.empty()) throw apps::UsageError("--prior and --no-prior contradict each other");
    std::vector<apps::NamedFile> inputs{{"--landmarks", landmarks_csv}, {"--avatar-landmarks", avatar_landmarks},
                                        {"--landmark-mean", mean_file}, {"--landmark-basis", basis_file},
                                        {"--prior", prior_path},        {"--video", video}};
    for (auto& input : apps::avatar_inputs("--avatar", avatar_path)) inputs.push_back(std::move(input));
    apps::check_outputs(inputs, {{"--csv", out_csv}, {"--render", out_render}, {"--gltf", out_gltf}});
    if (!out_render.empty()) apps::VideoFileWriter::check_name(out_render);
    // The tracked video, opened before the (long) retargeting so that a bad file is refused first.
    cv::VideoCapture capture = video.empty() ? cv::VideoCapture() : apps::open_video_file(video);

    const TrackingCsv input = read_tracking_csv(landmarks_csv);
    if (input.frames.empty()) throw Error(landmarks_csv.string() + ": no frames");
    const Avatar avatar = load_avatar(avatar_path, avatar_landmarks);
    const LandmarkModel3D model = LandmarkModel3D::load(
        mean_file.empty() ? apps::beside_avatar(avatar_path, "ibug68_mean_neutral.txt") : mean_file,
        basis_file.empty() ? apps::beside_avatar(avatar_path, "ibug68_identity_basis.txt") : basis_file);
    AnimationPrior prior;
    if (sequence.retarget.prior_weight > 0) {
      prior = AnimationPrior::read(ModelFile::load(prior_path.empty() ? default_animation_prior_path() : prior_path));
      std::fprintf(stderr, "prior: %s\n", prior.description().c_str());
    }
    std::fprintf(stderr, "avatar: %s, %d vertices, %d blendshapes\n", avatar.source().c_str(), avatar.num_vertices(),
                 avatar.num_blendshapes());

    // The user's neutral face K0, the key shapes, and every frame's coefficients.
    SequenceRetargeter retargeter(avatar, model, prior, sequence);
    std::vector<FrameResult> output;
    apps::Progress progress("retargeting", static_cast<int>(input.frames.size()));
    auto keep = [&](std::vector<FrameResult> ready) {
      for (auto& f : ready) output.push_back(std::move(f));
      progress.update(static_cast<int>(output.size()));
    };
    try {
      for (const auto& frame : input.frames) keep(retargeter.push(frame));
      keep(retargeter.finish());
    } catch (const Error& e) {
      throw Error(landmarks_csv.string() + ": " + e.what());
    }
    progress.finish();
    std::fprintf(stderr, "neutral: %s; solved %d of %d blendshapes (the others are written as 0)\n",
                 retargeter.calibration_report().c_str(), retargeter.num_solved(), avatar.num_blendshapes());
    const int failures = retargeter.statistics().failed_solves;

    // Times: the CSV's timestamps when they increase, else frame / fps (said on stderr), also in
    // the written CSV when the input had none (all 0).
    const double frame_rate = fps > 0 ? fps : 30.0;
    std::vector<const FrameResult*> solved_frames;
    for (const auto& f : output)
      if (f.success && !f.coefficients.empty() && std::isfinite(f.coefficients.front())) solved_frames.push_back(&f);
    bool timestamps_usable = true;
    for (std::size_t i = 1; i < solved_frames.size(); ++i)
      timestamps_usable = timestamps_usable && solved_frames[i]->timestamp > solved_frames[i - 1]->timestamp;
    auto time_of = [&](const FrameResult& f) { return timestamps_usable ? f.timestamp : f.frame / frame_rate; };
    const bool no_timestamps =
        std::all_of(output.begin(), output.end(), [](const FrameResult& f) { return f.timestamp == 0.0; });
    if (!timestamps_usable)
      std::fprintf(stderr, "ft-retarget: the CSV's timestamps %s, so frame / %g fps is used\n",
                   no_timestamps ? "are absent" : "do not increase", frame_rate);
    if (no_timestamps && output.size() > 1)
      for (auto& f : output) f.timestamp = f.frame / frame_rate;

    if (!out_csv.empty()) {
      TrackingCsvWriter writer(out_csv, avatar.names());
      for (const auto& frame : output) writer.write(frame);
      writer.close();
    }

    if (!out_gltf.empty()) {
      if (solved_frames.empty())
        throw Error(landmarks_csv.string() + ": no frame was retargeted; no animation to write");
      MorphAnimation animation;
      animation.names = avatar.names();
      animation.weights.resize(static_cast<Eigen::Index>(solved_frames.size()), avatar.num_blendshapes());
      for (std::size_t i = 0; i < solved_frames.size(); ++i) {
        animation.times.push_back(time_of(*solved_frames[i]));
        for (int j = 0; j < avatar.num_blendshapes(); ++j)
          animation.weights(static_cast<Eigen::Index>(i), j) =
              solved_frames[i]->coefficients[static_cast<std::size_t>(j)];
      }
      write_gltf_animation(out_gltf, avatar, animation);
    }

    if (!out_render.empty()) {
      double video_fps = frame_rate;
      cv::Size size;
      if (capture.isOpened()) {
        size = cv::Size(static_cast<int>(capture.get(cv::CAP_PROP_FRAME_WIDTH)),
                        static_cast<int>(capture.get(cv::CAP_PROP_FRAME_HEIGHT)));
        const double v = capture.get(cv::CAP_PROP_FPS);
        if (v > 0 && fps <= 0) video_fps = v;
      } else {
        // No video: the landmarks on black, in a canvas that holds them all.
        double max_x = 1, max_y = 1;
        for (const auto& f : output)
          if (f.success) {
            max_x = std::max(max_x, f.shape.col(0).maxCoeff());
            max_y = std::max(max_y, f.shape.col(1).maxCoeff());
          }
        size = cv::Size(static_cast<int>(std::ceil(max_x * 1.1)) / 2 * 2,
                        static_cast<int>(std::ceil(max_y * 1.1)) / 2 * 2);
      }
      if (size.width <= 0 || size.height <= 0) throw Error(video.string() + ": the video has no frame size");
      SideBySideWriter writer(out_render, avatar, size, video_fps, panel_height, render_options);
      std::map<int, const FrameResult*> by_frame;
      for (const auto& f : output) by_frame[f.frame] = &f;
      const int last_frame = output.back().frame;
      apps::Progress render_progress("rendering", last_frame + 1);
      for (int index = 0;; ++index) {
        cv::Mat frame;
        if (capture.isOpened()) {
          if (!capture.read(frame) || frame.empty()) break;
        } else {
          if (index > last_frame) break;
          frame = cv::Mat(size, CV_8UC3, cv::Scalar(0, 0, 0));
        }
        const auto it = by_frame.find(index);
        writer.write(frame, it == by_frame.end() ? nullptr : it->second);
        render_progress.update(std::min(index + 1, last_frame + 1));
      }
      writer.close();
      render_progress.finish();
    }

    const int retargeted = static_cast<int>(solved_frames.size());
    std::printf(
        "%d frames: %d retargeted, %d not tracked, %d solves failed; mean reprojection RMS %.2f px\n",
        static_cast<int>(output.size()), retargeted,
        static_cast<int>(std::count_if(output.begin(), output.end(), [](const FrameResult& f) { return !f.success; })),
        failures, retargeter.statistics().rms_error);
    if (!out_csv.empty()) std::printf("coefficients written to %s\n", out_csv.string().c_str());
    if (!out_gltf.empty()) std::printf("animated avatar written to %s\n", out_gltf.string().c_str());
    if (!out_render.empty()) std::printf("side-by-side video written to %s\n", out_render.string().c_str());
    return 0;
  });
}
