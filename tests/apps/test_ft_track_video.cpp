// ft-track on videos, end to end, with the shipped model: short clips cut from the demo video
// (and doctored: blank frames for a face that leaves and returns), and bad input.

#include <sys/stat.h>

#include <catch2/catch.hpp>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "facetrack/core/tracking_csv.hpp"
#include "run_tool.hpp"
#include "test_data.hpp"
#include "video_clips.hpp"

using namespace facetrack;
using namespace facetrack::testing;
namespace fs = std::filesystem;

namespace {

int frame_count(const fs::path& video) {
  cv::VideoCapture in(video.string());
  int n = 0;
  for (cv::Mat m; in.read(m);) ++n;
  return n;
}

// "ft-track --video VIDEO --csv CSV" with the 3D landmarks for the head pose taken from the
// shared data (the tool's default is relative to the working directory, which the tests'
// is not).
std::string track_video(const fs::path& video, const fs::path& csv) {
  const auto landmarks = shared_data("avatars/ict-face/ibug68_mean_neutral.txt");
  return "ft-track --video " + video.string() + " --csv " + csv.string() +
         (landmarks ? " --landmarks-3d " + landmarks->string() : std::string());
}

}  // namespace

TEST_CASE("ft-track tracks a video with the shipped model and writes one row per frame with the head pose",
          "[shared]") {
  FACETRACK_REQUIRE_SHARED(demo, "video/talking-face.mp4");
  TempDir out;
  cut_clip(demo, out / "clip.mp4", {0, 48});
  const ToolRun r =
      run_tool(track_video(out / "clip.mp4", out / "t.csv") + " --overlay " + (out / "overlay.mp4").string());
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("48 frames"));
  const TrackingCsv csv = read_tracking_csv(out / "t.csv");
  REQUIRE(csv.frames.size() == 48);
  int tracked = 0;
  for (const auto& f : csv.frames) {
    tracked += f.success;
    if (f.success) CHECK(f.scale > 0);
  }
  CHECK(tracked == 48);
  CHECK(csv.frames[10].timestamp == Approx(10 / 24.0).margin(1e-6));
  CHECK(frame_count(out / "overlay.mp4") == 48);
}

TEST_CASE("ft-track finds a face that left the picture within 3 frames of its return", "[shared]") {
  FACETRACK_REQUIRE_SHARED(demo, "video/talking-face.mp4");
  TempDir out;
  // 30 frames, then 12 blank ones, then 20 more: the face returns at frame 42.
  cut_clip(demo, out / "gap.mp4", {500, 50, 30, 12});
  const ToolRun r = run_tool(track_video(out / "gap.mp4", out / "t.csv"));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const TrackingCsv csv = read_tracking_csv(out / "t.csv");
  REQUIRE(csv.frames.size() == 62);
  for (int t = 0; t < 30; ++t) CHECK(csv.frames[static_cast<std::size_t>(t)].success);
  for (int t = 30; t < 42; ++t) CHECK_FALSE(csv.frames[static_cast<std::size_t>(t)].success);
  int first_found = -1;
  for (int t = 42; t < 62 && first_found < 0; ++t)
    if (csv.frames[static_cast<std::size_t>(t)].success) first_found = t;
  CHECK(first_found >= 42);
  CHECK(first_found <= 42 + 3);
}

TEST_CASE("ft-track --avatar retargets in the same pass: coefficient columns and the side-by-side video", "[shared]") {
  FACETRACK_REQUIRE_SHARED(avatar, "avatars/ict-face/ict-face.glb");
  FACETRACK_REQUIRE_SHARED(demo, "video/talking-face.mp4");
  TempDir out;
  cut_clip(demo, out / "clip.mp4", {100, 30});
  const ToolRun r = run_tool(track_video(out / "clip.mp4", out / "a.csv") + " --avatar " + avatar.string() +
                             " --render " + (out / "side.mp4").string());
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const TrackingCsv csv = read_tracking_csv(out / "a.csv");
  REQUIRE(csv.frames.size() == 30);
  REQUIRE(csv.coefficient_names.size() == 51);
  CHECK(std::find(csv.coefficient_names.begin(), csv.coefficient_names.end(), "jawOpen") !=
        csv.coefficient_names.end());
  for (const auto& f : csv.frames) {
    REQUIRE(f.success);
    REQUIRE(f.coefficients.size() == 51);
    for (double b : f.coefficients) {
      CHECK(b >= 0.0);
      CHECK(b <= 1.0);
    }
  }
  CHECK(frame_count(out / "side.mp4") == 30);
}

TEST_CASE("ft-track: bad videos and outputs are one-line errors or failed rows, never a crash or a clobbered file",
          "[shared]") {
  TempDir out;
  const std::string csv = (out / "t.csv").string();
  auto track = [&](const std::string& arguments) { return run_tool("ft-track " + arguments + " --csv " + csv); };

  std::ofstream(out / "t.csv") << "precious\n";
  SECTION("a missing video") {
    const ToolRun r = track("--video " + (out / "nope.mp4").string());
    CHECK(r.exit_code == 1);
    CHECK_THAT(r.output, Catch::Contains("nope.mp4: no such video file"));
  }
  SECTION("a zero-length file") {
    std::ofstream(out / "empty.mp4").flush();
    const ToolRun r = track("--video " + (out / "empty.mp4").string());
    CHECK(r.exit_code == 1);
    CHECK_THAT(r.output, Catch::Contains("empty.mp4: the video file is empty"));
  }
  SECTION("a corrupt file") {
    std::ofstream(out / "junk.mp4") << std::string(5000, 'x');
    const ToolRun r = track("--video " + (out / "junk.mp4").string());
    CHECK(r.exit_code == 1);
    CHECK_THAT(r.output, Catch::Contains("junk.mp4: "));
  }
  SECTION("a camera that does not open") {
    const ToolRun r = track("--camera 57 --no-window");
    CHECK(r.exit_code == 1);
    CHECK_THAT(r.output, Catch::Contains("camera 57: cannot open it"));
  }
  SECTION("--render without --avatar") {
    const ToolRun r = track("--video x.mp4 --render " + (out / "r.mp4").string());
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Catch::Contains("--render needs --avatar"));
  }
  SECTION("options that do not go together are usage errors: one line, exit code 2") {
    for (const auto& [arguments, message] :
         {std::pair<std::string, std::string>{"--video x.mp4 --image-root " + out.path().string(),
                                              "--image-root is for"},
          {"--images " + out.path().string() + " --render r.mp4", "--render is for videos"},
          {"", "give --images, --video or --camera"},
          {"--video x.mp4 --tracking-iterations 0", "at least one full iteration"}}) {
      const ToolRun r = track(arguments);
      INFO(arguments);
      CHECK(r.exit_code == 2);
      CHECK_THAT(r.output, Catch::StartsWith("ft-track: error: ") && Catch::Contains(message) &&
                               Catch::EndsWith("(see --help)\n"));
    }
  }
  // None of these touched the existing CSV.
  CHECK(slurp(out / "t.csv") == "precious\n");
}

TEST_CASE("ft-track: a video without a face gives failed rows; an unwritable CSV is an error", "[shared]") {
  FACETRACK_REQUIRE_SHARED(demo, "video/talking-face.mp4");
  TempDir out;
  {
    cv::VideoWriter writer((out / "grey.mp4").string(), cv::VideoWriter::fourcc('m', 'p', '4', 'v'), 24.0,
                           cv::Size(320, 240));
    REQUIRE(writer.isOpened());
    for (int k = 0; k < 10; ++k) writer.write(cv::Mat(240, 320, CV_8UC3, cv::Scalar(90, 120, 150)));
  }
  const ToolRun r = run_tool(track_video(out / "grey.mp4", out / "g.csv"));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const TrackingCsv csv = read_tracking_csv(out / "g.csv");
  REQUIRE(csv.frames.size() == 10);
  for (const auto& f : csv.frames) CHECK_FALSE(f.success);

  const ToolRun bad = run_tool(track_video(out / "grey.mp4", out / "no/such/dir/g.csv"));
  CHECK(bad.exit_code == 1);
  CHECK_THAT(bad.output, Catch::Contains("no/such/dir/g.csv"));
  // The error is the only line: the outputs are checked before the model is loaded.
  CHECK_THAT(bad.output, Catch::StartsWith("ft-track: error: "));
  CHECK(std::count(bad.output.begin(), bad.output.end(), '\n') == 1);
  // Nothing half-written left beside the outputs.
  int files = 0;
  for (const auto& entry : fs::directory_iterator(out.path())) files += entry.is_regular_file();
  CHECK(files == 2);  // grey.mp4 and g.csv
}

// SIGHUP (issue 20) is what a closed terminal sends.
TEST_CASE("ft-track: stopped by SIGINT, SIGTERM or SIGHUP, it leaves no temporary files and keeps the old outputs",
          "[shared]") {
  FACETRACK_REQUIRE_SHARED(demo, "video/talking-face.mp4");
  for (const char* signal : {"INT", "TERM", "HUP"}) {
    TempDir out;
    std::ofstream(out / "v.csv") << "previous\n";
    // The whole demo video takes some 10 s with an overlay, so the signal comes in the middle.
    const std::string command = std::string("timeout -s ") + signal + " 2 " + FACETRACK_BIN_DIR + "/" +
                                track_video(demo, out / "v.csv") + " --overlay " + (out / "o.mp4").string() +
                                " >/dev/null 2>&1";
    const int status = std::system(command.c_str());
    INFO("SIG" << signal << ", status " << status);
    CHECK(WIFEXITED(status));
    CHECK(WEXITSTATUS(status) == 124);  // timeout's code: the tool was stopped, not finished
    std::vector<std::string> left;
    for (const auto& entry : fs::directory_iterator(out.path())) left.push_back(entry.path().filename().string());
    CHECK(left == std::vector<std::string>{"v.csv"});
    CHECK(slurp(out / "v.csv") == "previous\n");
  }
}

// Issue 20: a folder, /dev/zero or a FIFO as --video gave "no such video file".
TEST_CASE("ft-track: a folder, a device or a pipe as --video is named for what it is") {
  TempDir out;
  std::filesystem::create_directory(out / "folder.mp4");
  REQUIRE(::mkfifo((out / "fifo.mp4").c_str(), 0600) == 0);
  for (const auto& [video, message] :
       {std::pair<std::string, std::string>{(out / "folder.mp4").string(), "folder.mp4: is a folder, not a video file"},
        {"/dev/zero", "/dev/zero: not a regular file"},
        {(out / "fifo.mp4").string(), "fifo.mp4: not a regular file"}}) {
    const ToolRun r = run_tool("ft-track --video " + video + " --csv " + (out / "t.csv").string());
    INFO(r.output);
    CHECK(r.exit_code == 1);
    CHECK_THAT(r.output, Catch::StartsWith("ft-track: error: ") && Catch::Contains(message));
    CHECK(std::count(r.output.begin(), r.output.end(), '\n') == 1);
  }
  CHECK_FALSE(std::filesystem::exists(out / "t.csv"));
}

namespace {

// Frames 0..count-1 of a `size` x `size` grey image sequence "<dir>/NN.png".
void write_sequence(const std::filesystem::path& dir, int count, int size) {
  std::filesystem::create_directories(dir);
  for (int k = 0; k < count; ++k) {
    char name[16];
    std::snprintf(name, sizeof name, "%02d.png", k);
    cv::imwrite((dir / name).string(), cv::Mat(size, size, CV_8UC3, cv::Scalar(40 + k, 90, 140)));
  }
}

}  // namespace

// Issue 20: an image sequence with a missing frame stopped there without a word.
TEST_CASE("ft-track: an image sequence with a gap, or a pattern printf cannot take, is refused before any work") {
  TempDir out;
  write_sequence(out / "frames", 6, 32);
  std::filesystem::remove(out / "frames" / "03.png");
  const std::string csv = " --csv " + (out / "t.csv").string();
  ToolRun r = run_tool("ft-track --video " + (out / "frames" / "%02d.png").string() + csv);
  INFO(r.output);
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.output, Catch::Contains("%02d.png: ") &&
                           Catch::Contains("03.png is missing, but the sequence goes on") && Catch::Contains("04.png"));
  for (const char* pattern : {"%s.png", "%02d%02d.png", "%x.png"}) {
    r = run_tool("ft-track --video '" + (out / "frames" / pattern).string() + "'" + csv);
    INFO(pattern << ": " << r.output);
    CHECK(r.exit_code == 1);
    CHECK_THAT(r.output, Catch::Contains("an image sequence names its frames with one %d or %0Nd"));
  }
  r = run_tool("ft-track --video " + (out / "frames" / "x%03d.png").string() + csv);
  CHECK_THAT(r.output, Catch::Contains("no first frame"));
  CHECK_FALSE(std::filesystem::exists(out / "t.csv"));
}

// Issue 20: a 1x1 video with --overlay blamed "no mp4v encoder for this name".
TEST_CASE("ft-track: an overlay of frames too small for mp4v says so, and leaves no output") {
  TempDir out;
  write_sequence(out / "tiny", 3, 1);
  const ToolRun r = run_tool("ft-track --video " + (out / "tiny" / "%02d.png").string() + " --csv " +
                             (out / "t.csv").string() + " --overlay " + (out / "o.mp4").string());
  INFO(r.output);
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.output, Catch::Contains("o.mp4: cannot write a video of 1 x 1 pixels (an mp4v video has 2 to 8191"));
  std::vector<std::string> left;
  for (const auto& entry : std::filesystem::directory_iterator(out.path())) left.push_back(entry.path().filename());
  CHECK(left == std::vector<std::string>{"tiny"});
}

// The side-by-side video is written to a staging name, too: its error names the user's file.
TEST_CASE("ft-track: a --render of frames too small for mp4v names the user's file, and leaves no output", "[shared]") {
  FACETRACK_REQUIRE_SHARED(avatar, "avatars/ict-face/ict-face.glb");
  TempDir out;
  write_sequence(out / "tiny", 3, 1);
  const ToolRun r = run_tool("ft-track --video " + (out / "tiny" / "%02d.png").string() + " --csv " +
                             (out / "t.csv").string() + " --avatar " + avatar.string() + " --render " +
                             (out / "o.mp4").string());
  INFO(r.output);
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.output, Catch::Contains(": cannot write a video of 0 x 0 pixels (an mp4v video has 2 to 8191"));
  CHECK_THAT(r.output, Catch::Contains((out / "o.mp4").string() + ": cannot write"));
  std::vector<std::string> left;
  for (const auto& entry : std::filesystem::directory_iterator(out.path())) left.push_back(entry.path().filename());
  CHECK(left == std::vector<std::string>{"tiny"});
}

// Issue 20: an mp4 whose time scale is 0 gave 1 of its frames with no warning.
TEST_CASE("ft-track: an mp4 that delivers fewer frames than it declares, or an absurd frame rate, is warned about",
          "[shared]") {
  FACETRACK_REQUIRE_SHARED(demo, "video/talking-face.mp4");
  TempDir out;
  cut_clip(demo, out / "clip.mp4", {0, 24});
  std::string bytes = slurp(out / "clip.mp4");
  const std::size_t mdhd = bytes.find("mdhd");
  REQUIRE(mdhd != std::string::npos);
  REQUIRE(bytes[mdhd + 4] == 0);  // version 0: flags (3), created (4), modified (4), then the time scale
  bytes.replace(mdhd + 16, 4, std::string(4, '\0'));  // time scale 0 (FFmpeg reads it as 1)
  std::ofstream(out / "ts0.mp4", std::ios::binary) << bytes;
  const ToolRun r = run_tool(track_video(out / "ts0.mp4", out / "t.csv"));
  INFO(r.output);
  CHECK(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("ft-track: warning: " + (out / "ts0.mp4").string() +
                                       ": a frame rate of 0.00195312 fps is not plausible; 25 fps is used"));
  CHECK_THAT(r.output, Catch::Contains("ts0.mp4: read 1 of the 24 frames its container declares"));
}
