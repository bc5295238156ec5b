// ft-retarget: blendshape coefficients for an avatar from tracked 68-point landmarks (a tracking
// CSV from ft-track or any tool), as a CSV, a side-by-side video and/or an animated glTF.

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <random>

#include "app_common.hpp"
#include "facetrack/animation_prior.hpp"
#include "facetrack/avatar.hpp"
#include "facetrack/avatar_render.hpp"
#include "facetrack/error.hpp"
#include "facetrack/gltf_animation.hpp"
#include "facetrack/key_shapes.hpp"
#include "facetrack/landmark_model_3d.hpp"
#include "facetrack/model_file.hpp"
#include "facetrack/retargeter.hpp"
#include "facetrack/tracking_csv.hpp"

using namespace facetrack;
namespace fs = std::filesystem;

namespace {

// The shipped prior: the source tree's models/ (a build tree), else the installed share folder.
fs::path default_prior() {
  const fs::path name = "animation-prior.ftm";
#ifdef FACETRACK_SOURCE_MODELS_DIR
  if (fs::exists(fs::path(FACETRACK_SOURCE_MODELS_DIR) / name)) return fs::path(FACETRACK_SOURCE_MODELS_DIR) / name;
#endif
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path installed = exe.parent_path().parent_path() / "share" / "facetrack" / "models" / name;
    if (fs::exists(installed, ec)) return installed;
  }
  return fs::path("models") / name;
}

// A file beside the avatar (for an OBJ folder: in it or in its parent).
fs::path beside_avatar(const fs::path& avatar, const std::string& name) {
  std::error_code ec;
  const fs::path folder = fs::is_directory(avatar, ec) ? avatar : avatar.parent_path();
  if (fs::exists(folder / name, ec) || !fs::exists(folder.parent_path() / name, ec)) return folder / name;
  return folder.parent_path() / name;
}

void check_output(const fs::path& path, const char* what) {
  if (path.empty()) return;
  std::error_code ec;
  const fs::path folder = path.has_parent_path() ? path.parent_path() : fs::path(".");
  if (!fs::is_directory(folder, ec)) throw Error(path.string() + ": cannot write " + what + " (folder does not exist)");
  if (fs::is_directory(path, ec)) throw Error(path.string() + ": cannot write " + what + " (it is a folder)");
}

// Landmarks (green) and, on failed frames, a note, drawn on a copy of the frame.
cv::Mat draw_landmarks(const cv::Mat& frame, const FrameResult* result) {
  cv::Mat out = frame.clone();
  if (result && result->success) {
    const double radius = std::max(1.0, out.rows / 250.0);
    for (int i = 0; i < result->shape.rows(); ++i)
      cv::circle(out, cv::Point2d(result->shape(i, 0), result->shape(i, 1)), static_cast<int>(radius),
                 cv::Scalar(0, 255, 0), cv::FILLED, cv::LINE_AA);
  } else {
    cv::putText(out, "no face", cv::Point(10, 25), cv::FONT_HERSHEY_SIMPLEX, 0.7, cv::Scalar(0, 0, 255), 2);
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "ft-retarget: blendshape coefficients for an avatar from tracked landmarks (a tracking CSV), written as a CSV, "
      "a side-by-side video and/or an animated glTF"};
  fs::path landmarks_csv, avatar_path = apps::shared_data_root() / "avatars" / "ict-face" / "ict-face.glb";
  fs::path avatar_landmarks, mean_file, basis_file, prior_path = default_prior();
  fs::path out_csv, out_render, video, out_gltf;
  bool no_prior = false, include_gaze = false;
  int neutral_frame = -1;
  double fps = 0;
  RetargetOptions options;
  NeutralFrameOptions neutral_options;
  LandmarkFitOptions fit_options;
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
  app.add_option("--prior", prior_path, "Animation prior (.ftm, made by ft-train-prior)")->capture_default_str();
  app.add_flag("--no-prior", no_prior, "Solve without the animation prior (w1 = 0)");
  app.add_option("--csv", out_csv, "Write the tracking CSV with one coefficient column per blendshape");
  app.add_option("--render", out_render, "Write a side-by-side video (mp4v): input with landmarks | avatar");
  app.add_option("--video", video, "The tracked video, for --render (without it the landmarks are drawn on black)");
  app.add_option("--gltf", out_gltf, "Write the avatar with the animation as glTF morph-weight keyframes (.glb)");
  app.add_option("--neutral-frame", neutral_frame,
                 "Frame number of the user's neutral frontal face (default: chosen automatically)");
  app.add_option("--neutral-seconds", neutral_options.search_seconds,
                 "Automatic neutral frame: search the first this many seconds")
      ->capture_default_str();
  app.add_option("--neutral-max-rotation", neutral_options.max_rotation_degrees,
                 "Automatic neutral frame: largest yaw or pitch, degrees")
      ->capture_default_str();
  app.add_option("--fps", fps, "Frame rate when the CSV has no timestamps, and of --render without --video")
      ->capture_default_str();
  app.add_option("--prior-weight", options.prior_weight, "w1 of eq. 21: weight of -ln N(b, b_-1, b_-2)")
      ->capture_default_str();
  app.add_option("--jaw-weight", options.jaw_weight, "Weight of the jaw landmarks 0-16 (squared residuals)")
      ->capture_default_str();
  app.add_option("--alternations", options.alternations, "Pose/coefficient alternations per frame")
      ->capture_default_str();
  app.add_option("--joint-iterations", options.joint_iterations,
                 "Joint pose+coefficient Levenberg-Marquardt iterations per frame after the alternation (0: none)")
      ->capture_default_str();
  app.add_flag("--include-gaze", include_gaze,
               "Also solve the eye-gaze shapes (eyeLook*; barely observable from 68 landmarks, 0 by default)");
  app.add_option("--render-height", panel_height, "Height of each --render panel (default: the video's)");
  CLI11_PARSE(app, argc, argv);

  return apps::run_tool("ft-retarget", [&] {
    if (out_csv.empty() && out_render.empty() && out_gltf.empty())
      throw Error("nothing to write: give --csv, --render and/or --gltf");
    if (!video.empty() && out_render.empty()) throw Error("--video is only used with --render");
    if (fps < 0) throw Error("--fps must be positive");
    if (include_gaze) options.excluded_prefixes.clear();
    if (no_prior) options.prior_weight = 0;
    options.validate();
    neutral_options.validate();
    check_output(out_csv, "the CSV");
    check_output(out_render, "the video");
    check_output(out_gltf, "the glTF file");

    const TrackingCsv input = read_tracking_csv(landmarks_csv);
    if (input.frames.empty()) throw Error(landmarks_csv.string() + ": no frames");
    const Avatar avatar = load_avatar(avatar_path, avatar_landmarks);
    const LandmarkModel3D model = LandmarkModel3D::load(
        mean_file.empty() ? beside_avatar(avatar_path, "ibug68_mean_neutral.txt") : mean_file,
        basis_file.empty() ? beside_avatar(avatar_path, "ibug68_identity_basis.txt") : basis_file);
    AnimationPrior prior;
    if (options.prior_weight > 0) {
      prior = AnimationPrior::read(ModelFile::load(prior_path));
      std::fprintf(stderr, "prior: %s\n", prior.description().c_str());
    }
    std::fprintf(stderr, "avatar: %s, %d vertices, %d blendshapes\n", avatar.source().c_str(), avatar.num_vertices(),
                 avatar.num_blendshapes());

    // The user's neutral face K0 and key shapes.
    LandmarkFit neutral;
    if (neutral_frame >= 0) {
      const auto it = std::find_if(input.frames.begin(), input.frames.end(),
                                   [&](const FrameResult& f) { return f.frame == neutral_frame; });
      if (it == input.frames.end())
        throw Error(landmarks_csv.string() + ": no frame " + std::to_string(neutral_frame) + " (--neutral-frame)");
      if (!it->success)
        throw Error(landmarks_csv.string() + ": frame " + std::to_string(neutral_frame) +
                    " was not tracked (--neutral-frame)");
      neutral = model.fit(it->shape, fit_options);
      std::fprintf(stderr, "neutral frame: %d (given)\n", neutral_frame);
    } else {
      NeutralFrameChoice choice = choose_neutral_frame(input.frames, model, neutral_options, fit_options);
      std::fprintf(stderr, "neutral frame: %d (%s; score %.3f)\n", choice.frame, choice.reason.c_str(), choice.score);
      neutral = std::move(choice.fit);
    }
    const KeyShapes keys = make_key_shapes(avatar, neutral.shape);
    Retargeter retargeter(keys, options, prior);
    std::fprintf(stderr, "solving %zu of %d blendshapes (the others are written as 0)\n", retargeter.solved().size(),
                 avatar.num_blendshapes());

    // Retarget every frame.
    std::vector<FrameResult> output = input.frames;
    apps::Progress progress("retargeting", static_cast<int>(output.size()));
    int failures = 0, done = 0;
    double rms_total = 0;
    for (auto& frame : output) {
      frame.coefficients.clear();
      if (frame.success) {
        const RetargetResult r = retargeter.fit(frame.shape);
        if (r.success) {
          frame.coefficients.assign(r.coefficients.data(), r.coefficients.data() + r.coefficients.size());
          frame.rotation = r.pose.rotation;
          frame.scale = r.pose.scale;
          frame.translation = r.pose.translation;
          rms_total += r.rms_error;
        } else {
          // Keep the landmarks: the tracker found a face even if the solve failed.
          frame.coefficients.assign(static_cast<std::size_t>(avatar.num_blendshapes()), std::nan(""));
          ++failures;
        }
      } else {
        retargeter.reset();
      }
      progress.update(++done);
    }
    progress.finish();

    if (!out_csv.empty()) {
      TrackingCsvWriter writer(out_csv, avatar.names());
      for (const auto& frame : output) writer.write(frame);
      writer.close();
    }

    // Keyframe times: the CSV's timestamps when they increase, else frame / fps.
    const double frame_rate = fps > 0 ? fps : 30.0;
    std::vector<const FrameResult*> solved_frames;
    for (const auto& f : output)
      if (f.success && !f.coefficients.empty() && std::isfinite(f.coefficients.front())) solved_frames.push_back(&f);
    bool timestamps_usable = true;
    for (std::size_t i = 1; i < solved_frames.size(); ++i)
      timestamps_usable = timestamps_usable && solved_frames[i]->timestamp > solved_frames[i - 1]->timestamp;
    auto time_of = [&](const FrameResult& f) { return timestamps_usable ? f.timestamp : f.frame / frame_rate; };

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
      cv::VideoCapture capture;
      double video_fps = frame_rate;
      cv::Size size;
      if (!video.empty()) {
        if (!capture.open(video.string())) throw Error(video.string() + ": cannot open video");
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
      const int height = panel_height > 0 ? panel_height : size.height;
      const int width = static_cast<int>(std::lround(size.width * static_cast<double>(height) / size.height)) / 2 * 2;
      render_options.size = cv::Size(width, height);
      std::map<int, const FrameResult*> by_frame;
      for (const auto& f : output) by_frame[f.frame] = &f;
      const int last_frame = output.back().frame;

      std::random_device entropy;
      fs::path temporary = out_render;
      temporary.replace_filename(out_render.stem().string() + ".tmp-" + std::to_string(entropy()) +
                                 out_render.extension().string());
      cv::VideoWriter writer(temporary.string(), cv::VideoWriter::fourcc('m', 'p', '4', 'v'), video_fps,
                             cv::Size(2 * width, height));
      if (!writer.isOpened()) throw Error(out_render.string() + ": cannot write video (mp4v)");
      const WeakPerspectivePose framing = framing_pose(avatar.neutral(), render_options.size, {0, 0, 0}, 0.85);
      Eigen::VectorXd held = Eigen::VectorXd::Zero(avatar.num_blendshapes());
      Eigen::Vector3d held_rotation = Eigen::Vector3d::Zero();
      apps::Progress render_progress("rendering", last_frame + 1);
      try {
        for (int index = 0;; ++index) {
          cv::Mat frame;
          if (capture.isOpened()) {
            if (!capture.read(frame) || frame.empty()) break;
          } else {
            if (index > last_frame) break;
            frame = cv::Mat(size, CV_8UC3, cv::Scalar(0, 0, 0));
          }
          if (frame.channels() == 1) cv::cvtColor(frame, frame, cv::COLOR_GRAY2BGR);
          const auto it = by_frame.find(index);
          const FrameResult* result = it == by_frame.end() ? nullptr : it->second;
          cv::Mat left = draw_landmarks(frame, result);
          if (left.size() != render_options.size) cv::resize(left, left, render_options.size, 0, 0, cv::INTER_AREA);
          if (result && result->success && !result->coefficients.empty() && std::isfinite(result->coefficients[0])) {
            held = Eigen::Map<const Eigen::VectorXd>(result->coefficients.data(),
                                                     static_cast<Eigen::Index>(result->coefficients.size()));
            held_rotation = result->rotation;
          }
          // The avatar turns with the head but stays centred and at a fixed size.
          WeakPerspectivePose pose = framing_pose(avatar.neutral(), render_options.size, held_rotation, 0.85);
          pose.scale = framing.scale;
          cv::Mat right = render_mesh(avatar.evaluate(held), avatar.triangles(), pose, render_options);
          cv::Mat side;
          cv::hconcat(left, right, side);
          writer.write(side);
          render_progress.update(std::min(index + 1, last_frame + 1));
        }
        writer.release();
      } catch (...) {
        writer.release();
        std::error_code ec;
        fs::remove(temporary, ec);
        throw;
      }
      render_progress.finish();
      std::error_code ec;
      fs::rename(temporary, out_render, ec);
      if (ec) {
        fs::remove(temporary, ec);
        throw Error(out_render.string() + ": cannot replace file: " + ec.message());
      }
    }

    const int retargeted = static_cast<int>(solved_frames.size());
    std::printf(
        "%d frames: %d retargeted, %d not tracked, %d solves failed; mean reprojection RMS %.2f px\n",
        static_cast<int>(output.size()), retargeted,
        static_cast<int>(std::count_if(output.begin(), output.end(), [](const FrameResult& f) { return !f.success; })),
        failures, retargeted > 0 ? rms_total / retargeted : 0.0);
    if (!out_csv.empty()) std::printf("coefficients written to %s\n", out_csv.string().c_str());
    if (!out_gltf.empty()) std::printf("animated avatar written to %s\n", out_gltf.string().c_str());
    if (!out_render.empty()) std::printf("side-by-side video written to %s\n", out_render.string().c_str());
    return 0;
  });
}
