// ft-retarget: blendshape coefficients for an avatar from tracked 68-point landmarks (a tracking
// CSV from ft-track or any tool), as a CSV, a side-by-side video and/or an animated glTF. The
// options bind straight to RetargetToolOptions and the library's option structs; the work is
// retarget_csv.cpp, and the time line's policies are the library's (sequence_timeline.hpp).

#include <CLI/CLI.hpp>

#include "app_common.hpp"
#include "facetrack/retarget/sequence_timeline.hpp"
#include "retarget_csv.hpp"
#include "retarget_options.hpp"

using namespace facetrack;

namespace {

void add_file_options(CLI::App& app, apps::RetargetToolOptions& o) {
  app.add_option("--landmarks", o.landmarks_csv, "Tracking CSV (ft-track's format, docs/retargeting.md)")->required();
  app.add_option("--avatar", o.avatar, "Avatar: a .glb/.gltf with named morph targets, or an OBJ folder")
      ->capture_default_str();
  app.add_option("--avatar-landmarks", o.avatar_landmarks,
                 "The avatar's 68 landmark vertex indices (default: landmarks_ibug68.txt beside the avatar)");
  app.add_option("--landmark-mean", o.landmark_mean,
                 "3D landmark model mean (default: ibug68_mean_neutral.txt beside the avatar)");
  app.add_option("--landmark-basis", o.landmark_basis,
                 "3D landmark model identity basis (default: ibug68_identity_basis.txt beside the avatar)");
  app.add_option("--prior", o.prior, "Animation prior (.ftm, made by ft-train-prior; default: the shipped one)");
  app.add_flag("--no-prior", o.no_prior, "Solve without the animation prior (w1 = 0)");
  app.add_option("--csv", o.out_csv, "Write the tracking CSV with one coefficient column per blendshape");
  app.add_option("--render", o.out_render,
                 "Write a side-by-side video (mp4v): input with landmarks | avatar. Without --video, one frame per "
                 "frame number of the CSV (a CSV whose numbers leave more than " +
                     std::to_string(SequenceTimelineOptions{}.max_missing_frames) +
                     " frames without a row is refused)");
  app.add_option("--video", o.video, "The tracked video, for --render (without it the landmarks are drawn on black)");
  apps::add_animation_file_options(app, o.out_gltf, o.gltf_head_node, o.out_livelink);
  app.add_option("--ease-seconds", o.live_face.ease_seconds,
                 "--livelink-csv: rows without a face ease to the neutral pose over this many seconds")
      ->capture_default_str();
  app.add_option("--fps", o.fps,
                 "Frame rate of frame / fps, the times used when the CSV's timestamps are absent, out of range or "
                 "do not increase (default 30), and of --render without --video")
      ->capture_default_str();
  app.add_option("--render-height", o.panel_height, "Height of each --render panel (default: the video's)");
}

void add_solve_options(CLI::App& app, apps::RetargetToolOptions& o) {
  apps::add_retarget_options(app, o.sequence, "Animation");
  app.add_flag("--include-gaze", o.include_gaze,
               "Also solve the eye-gaze shapes: removes eyeLook from --exclude-shapes (barely observable from 68 "
               "landmarks)");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "ft-retarget: blendshape coefficients for an avatar from tracked landmarks (a tracking CSV), written as a CSV, "
      "a side-by-side video and/or an animated glTF"};
  apps::RetargetToolOptions options;
  options.avatar = apps::shared_data_root() / "avatars" / "ict-face" / "ict-face.glb";
  add_file_options(app, options);
  add_solve_options(app, options);
  return apps::run_tool("ft-retarget", app, argc, argv, [&] { return apps::retarget_tracking_csv(options); });
}
