// ft-track run as an installed tool is: from a folder with no ../shared beside it and no
// FACETRACK_DATA, with the shipped model, whose mean 3D head (section HEAD) gives the head pose.

#include <catch2/catch.hpp>
#include <opencv2/videoio.hpp>

#include "facetrack/core/tracking_csv.hpp"
#include "facetrack/track/face_model.hpp"
#include "run_tool.hpp"
#include "test_data.hpp"
#include "video_clips.hpp"

using namespace facetrack;
using namespace facetrack::testing;
namespace fs = std::filesystem;

namespace {

// Frames with a head pose (a positive scale and a rotation), of the successful ones.
int frames_with_pose(const TrackingCsv& csv) {
  int with_pose = 0;
  for (const auto& f : csv.frames) with_pose += f.success && f.scale > 0 && f.rotation.norm() > 0;
  return with_pose;
}

}  // namespace

TEST_CASE("ft-track from a folder without ../shared writes a real head pose from the model's mean head", "[shared]") {
  FACETRACK_REQUIRE_SHARED(demo, "video/talking-face.mp4");
  TempDir dir;
  fs::create_directories(dir / "work" / "here");
  const fs::path here = dir / "work" / "here";
  REQUIRE_FALSE(fs::exists(here / ".." / "shared"));
  cut_clip(demo, dir / "clip.mp4", {0, 24});
  const ToolRun r = run_tool_in(here, "ft-track --video " + (dir / "clip.mp4").string() + " --csv t.csv");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.output, !Catch::Contains("warning"));
  const TrackingCsv csv = read_tracking_csv(here / "t.csv");
  REQUIRE(csv.frames.size() == 24);
  CHECK(frames_with_pose(csv) == 24);
  // The same pose as from the ICT avatar's file the model's head was read from.
  FACETRACK_REQUIRE_SHARED(ict, "avatars/ict-face/ibug68_mean_neutral.txt");
  const ToolRun with_file = run_tool("ft-track --video " + (dir / "clip.mp4").string() + " --csv " +
                                     (dir / "f.csv").string() + " --landmarks-3d " + ict.string());
  REQUIRE(with_file.exit_code == 0);
  const TrackingCsv from_file = read_tracking_csv(dir / "f.csv");
  REQUIRE(from_file.frames.size() == 24);
  for (std::size_t i = 0; i < csv.frames.size(); ++i) {
    CHECK(csv.frames[i].rotation == from_file.frames[i].rotation);
    CHECK(csv.frames[i].scale == from_file.frames[i].scale);
  }
}

TEST_CASE("ft-track with a model from before the mean head: pose 0 and a warning, or from --landmarks-3d", "[shared]") {
  FACETRACK_REQUIRE_SHARED(demo, "video/talking-face.mp4");
  FACETRACK_REQUIRE_SHARED(ict, "avatars/ict-face/ibug68_mean_neutral.txt");
  TempDir dir;
  FaceModel old_model = FaceModel::load(default_model_path());
  REQUIRE_FALSE(old_model.head_pose.empty());
  old_model.head_pose = {};
  old_model.save(dir / "old.ftm");
  cut_clip(demo, dir / "clip.mp4", {0, 12});
  const std::string track = "ft-track --model " + (dir / "old.ftm").string() + " --video " +
                            (dir / "clip.mp4").string() + " --csv " + (dir / "t.csv").string();
  const ToolRun headless = run_tool_in(dir.path(), track);
  INFO(headless.output);
  REQUIRE(headless.exit_code == 0);
  CHECK_THAT(headless.output, Catch::Contains("old.ftm has no mean 3D head") && Catch::Contains("pose columns are 0") &&
                                  Catch::Contains("--landmarks-3d"));
  CHECK(frames_with_pose(read_tracking_csv(dir / "t.csv")) == 0);
  const ToolRun given = run_tool_in(dir.path(), track + " --landmarks-3d " + ict.string());
  INFO(given.output);
  REQUIRE(given.exit_code == 0);
  CHECK_THAT(given.output, !Catch::Contains("warning"));
  CHECK(frames_with_pose(read_tracking_csv(dir / "t.csv")) == 12);
}
