// ft-track's live output end to end: a loopback VMC receiver decodes every bundle of a short clip
// and compares it with the CSV of the same run; blank frames send OK 0 and no NaN; --realtime
// takes the clip's duration; the Live Link Face CSV; bad HOST:PORT and contradicting options.

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>
#include <algorithm>

#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <fstream>
#include <opencv2/videoio.hpp>
#include <sstream>

#include "facetrack/core/tracking_csv.hpp"
#include "run_tool.hpp"
#include "test_data.hpp"
#include "video_clips.hpp"
#include "vmc_receiver.hpp"

using namespace facetrack;
using namespace facetrack::testing;
namespace fs = std::filesystem;

namespace {

// The first 100 frames of the demo video keep these runs short (CI).
constexpr int kClipFrames = 100;

std::string live_run(const fs::path& video, const fs::path& csv, const std::string& extra) {
  const auto avatar = shared_data("avatars/ict-face/ict-face.glb");
  const auto landmarks = shared_data("avatars/ict-face/ibug68_mean_neutral.txt");
  return "ft-track --video " + video.string() + " --csv " + csv.string() + " --avatar " + avatar->string() +
         " --landmarks-3d " + landmarks->string() + " " + extra;
}

// One decoded bundle, checked to be what the protocol (vmc.hpp) lays down; fills the values.
struct Bundle {
  std::vector<std::string> names;
  std::vector<float> values;
  Eigen::Vector4d head;  // x y z w
  int ok = -1;
  float time = NAN;
};

bool decode(const OscBundle& raw, Bundle& out) {
  const auto& m = raw.messages;
  std::size_t i = 0;
  for (; i < m.size() && m[i].path == "/VMC/Ext/Blend/Val"; ++i) {
    if (m[i].types != "sf") return false;
    out.names.push_back(std::get<std::string>(m[i].args[0]));
    out.values.push_back(std::get<float>(m[i].args[1]));
  }
  if (m.size() != i + 4 || m[i].path != "/VMC/Ext/Blend/Apply" || m[i + 1].path != "/VMC/Ext/Bone/Pos" ||
      m[i + 1].types != "sfffffff" || std::get<std::string>(m[i + 1].args[0]) != "Head" ||
      m[i + 2].path != "/VMC/Ext/OK" || m[i + 2].types != "i" || m[i + 3].path != "/VMC/Ext/T" || m[i + 3].types != "f")
    return false;
  for (int k = 0; k < 4; ++k) out.head(k) = std::get<float>(m[i + 1].args[static_cast<std::size_t>(4 + k)]);
  out.ok = std::get<int>(m[i + 2].args[0]);
  out.time = std::get<float>(m[i + 3].args[0]);
  return true;
}

bool finite(const Bundle& b) {
  for (float v : b.values)
    if (!std::isfinite(v)) return false;
  return b.head.allFinite() && std::isfinite(b.time);
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> fields;
  std::stringstream in(line);
  for (std::string field; std::getline(in, field, ',');) fields.push_back(field);
  return fields;
}

}  // namespace

TEST_CASE("ft-track --vmc: one well-formed bundle per frame, equal to the CSV of the same run", "[shared]") {
  FACETRACK_REQUIRE_SHARED(demo, "video/talking-face.mp4");
  TempDir out;
  VmcReceiver receiver;
  const ToolRun r = run_tool(live_run(demo, out / "c.csv",
                                      "--max-frames " + std::to_string(kClipFrames) + " --vmc " + receiver.endpoint() +
                                          " --livelink-csv " + (out / "ll.csv").string()));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("latency from capture to bundle sent: median"));
  const TrackingCsv csv = read_tracking_csv(out / "c.csv");
  REQUIRE(csv.frames.size() == kClipFrames);
  receiver.wait_for(kClipFrames, std::chrono::milliseconds(3000));
  const auto bundles = receiver.bundles();
  CHECK(receiver.loose_messages() == 0);
  REQUIRE(bundles.size() == csv.frames.size());  // loopback: none lost

  int well_formed_tracked = 0, tracked = 0;
  double largest_difference = 0;
  for (std::size_t f = 0; f < csv.frames.size(); ++f) {
    const FrameResult& row = csv.frames[f];
    Bundle b;
    const bool ok = decode(bundles[f], b);
    CHECK(ok);
    if (!ok) continue;
    CHECK(finite(b));
    CHECK(b.head.norm() == Approx(1.0).margin(1e-5));
    CHECK(b.time == Approx(row.timestamp).margin(1e-5));
    CHECK(b.names == csv.coefficient_names);
    const bool has_face = row.success && std::isfinite(row.coefficients.front());
    CHECK(b.ok == (has_face ? 1 : 0));
    if (!row.success) continue;
    ++tracked;
    if (!has_face || b.names != csv.coefficient_names || b.head.norm() < 0.999) continue;
    ++well_formed_tracked;
    for (std::size_t j = 0; j < b.values.size(); ++j)
      largest_difference = std::max(largest_difference, std::abs(b.values[j] - row.coefficients[j]));
  }
  CHECK(well_formed_tracked >= 0.99 * tracked);
  CHECK(largest_difference < 1e-4);

  // The Live Link Face CSV of the same run: 63 columns, one row per frame, JawOpen = jawOpen.
  std::ifstream in(out / "ll.csv");
  std::string header, line;
  std::getline(in, header);
  const auto columns = split(header);
  REQUIRE(columns.size() == 63);
  CHECK(columns[0] == "Timecode");
  CHECK(columns[1] == "BlendShapeCount");
  const auto jaw_column =
      static_cast<std::size_t>(std::find(columns.begin(), columns.end(), "JawOpen") - columns.begin());
  const auto jaw = static_cast<std::size_t>(
      std::find(csv.coefficient_names.begin(), csv.coefficient_names.end(), "jawOpen") - csv.coefficient_names.begin());
  REQUIRE(jaw < csv.coefficient_names.size());
  std::size_t row = 0;
  for (; std::getline(in, line); ++row) {
    const auto fields = split(line);
    REQUIRE(fields.size() == 63);
    REQUIRE(row < csv.frames.size());
    CHECK(fields[1] == "61");
    const FrameResult& frame = csv.frames[row];
    if (frame.success) CHECK(std::stod(fields[jaw_column]) == Approx(frame.coefficients[jaw]).margin(1e-6));
  }
  CHECK(row == csv.frames.size());
}

TEST_CASE("ft-track --vmc: blank frames send OK 0 and ease to neutral, never NaN", "[shared]") {
  FACETRACK_REQUIRE_SHARED(demo, "video/talking-face.mp4");
  TempDir out;
  cut_clip(demo, out / "blank.mp4", {0, 40, 24, 30});  // 24 frames, 30 blank ones (1.25 s), 16 frames
  VmcReceiver receiver;
  const ToolRun r = run_tool(live_run(out / "blank.mp4", out / "c.csv", "--vmc " + receiver.endpoint()));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const TrackingCsv csv = read_tracking_csv(out / "c.csv");
  receiver.wait_for(csv.frames.size(), std::chrono::milliseconds(3000));
  const auto bundles = receiver.bundles();
  REQUIRE(bundles.size() == csv.frames.size());
  int lost = 0;
  for (std::size_t f = 0; f < bundles.size(); ++f) {
    Bundle b;
    REQUIRE(decode(bundles[f], b));
    CHECK(finite(b));
    CHECK(b.head.norm() == Approx(1.0).margin(1e-5));
    if (csv.frames[f].success) continue;
    ++lost;
    CHECK(b.ok == 0);
    // The default easing (0.5 s) has reached neutral a second into the blank.
    if (csv.frames[f].timestamp > 1.0 + 24 / 24.0 && f > 0 && !csv.frames[f - 1].success) {
      for (float v : b.values) CHECK(v == 0.0f);
      CHECK(std::abs(b.head(3)) == Approx(1.0).margin(1e-6));
    }
  }
  CHECK(lost >= 20);
}

TEST_CASE("ft-track --realtime plays the clip at its frame rate", "[shared]") {
  FACETRACK_REQUIRE_SHARED(demo, "video/talking-face.mp4");
  TempDir out;
  cv::VideoCapture video(demo.string());
  const double fps = video.get(cv::CAP_PROP_FPS);
  REQUIRE(fps > 0);
  VmcReceiver receiver;
  const ToolRun r = run_tool(live_run(
      demo, out / "c.csv", "--realtime --max-frames " + std::to_string(kClipFrames) + " --vmc " + receiver.endpoint()));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  receiver.wait_for(1, std::chrono::milliseconds(1000));
  const auto bundles = receiver.bundles();
  REQUIRE(bundles.size() >= 2);
  // From the second bundle to the last (the first frame also pays for the detector and the first
  // neutral face): the clip's time between them, within 10%. A frame dropped to keep up shortens
  // the count, not the time.
  Bundle second, last;
  REQUIRE(decode(bundles[1], second));
  REQUIRE(decode(bundles.back(), last));
  const double span = std::chrono::duration<double>(bundles.back().received - bundles[1].received).count();
  CHECK(last.time == Approx((kClipFrames - 1) / fps).margin(1.5 / fps));
  CHECK(span == Approx(last.time - second.time).epsilon(0.10));
  CHECK(span > 0.8 * (kClipFrames - 2) / fps);
}

TEST_CASE("ft-track --camera: live calibration by default, coefficients from the first tracked frame", "[shared]") {
  // No camera on a test machine: a clip given as the camera's stream is read as a camera is (its
  // own thread, only the newest frame kept, timestamps from the capture times).
  FACETRACK_REQUIRE_SHARED(demo, "video/talking-face.mp4");
  TempDir out;
  cut_clip(demo, out / "clip.mp4", {0, 60});
  VmcReceiver receiver;
  const auto avatar = shared_data("avatars/ict-face/ict-face.glb");
  const ToolRun r =
      run_tool("ft-track --camera " + (out / "clip.mp4").string() + " --no-window --csv " + (out / "c.csv").string() +
               " --avatar " + avatar->string() + " --vmc " + receiver.endpoint());
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("live calibration: coefficients from the first tracked frame"));
  CHECK_THAT(r.output, Catch::Contains("c in the window recalibrates"));
  CHECK_THAT(r.output, !Catch::Contains("held back"));
  const TrackingCsv csv = read_tracking_csv(out / "c.csv");
  REQUIRE_FALSE(csv.frames.empty());
  for (std::size_t f = 1; f < csv.frames.size(); ++f) {
    CHECK(csv.frames[f].frame > csv.frames[f - 1].frame);
    CHECK(csv.frames[f].timestamp > csv.frames[f - 1].timestamp);
  }
  receiver.wait_for(csv.frames.size(), std::chrono::milliseconds(3000));
  CHECK(receiver.bundles().size() == csv.frames.size());
  // The first tracked frame already has its coefficients (a provisional neutral face).
  const auto first = std::find_if(csv.frames.begin(), csv.frames.end(), [](const FrameResult& f) { return f.success; });
  REQUIRE(first != csv.frames.end());
  REQUIRE(first->coefficients.size() == csv.coefficient_names.size());
  CHECK(std::isfinite(first->coefficients.front()));
}

TEST_CASE("ft-track --camera: Ctrl-C ends the session with its outputs written", "[shared]") {
  FACETRACK_REQUIRE_SHARED(demo, "video/talking-face.mp4");
  TempDir out;
  VmcReceiver receiver;
  const auto avatar = shared_data("avatars/ict-face/ict-face.glb");
  // The whole demo video as the camera's stream: it runs for seconds, and the signal comes as
  // soon as the first bundle arrives.
  const std::string command = std::string("exec ") + FACETRACK_BIN_DIR + "/ft-track --camera " + demo.string() +
                              " --no-window --csv " + (out / "c.csv").string() + " --avatar " + avatar->string() +
                              " --livelink-csv " + (out / "ll.csv").string() + " --vmc " + receiver.endpoint() + " >" +
                              (out / "log.txt").string() + " 2>&1 </dev/null";
  const pid_t pid = fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  receiver.wait_for(1, std::chrono::milliseconds(60000));
  const bool started = !receiver.bundles().empty();
  kill(pid, SIGINT);
  int status = 0;
  waitpid(pid, &status, 0);
  std::ifstream log(out / "log.txt");
  const std::string output((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
  INFO(output);
  REQUIRE(started);
  CHECK(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 0);
  CHECK_THAT(output, Catch::Contains("stopped (Ctrl-C): writing the outputs"));
  const TrackingCsv csv = read_tracking_csv(out / "c.csv");
  CHECK_FALSE(csv.frames.empty());
  CHECK(fs::exists(out / "ll.csv"));
  std::vector<std::string> left;
  for (const auto& entry : fs::directory_iterator(out.path())) left.push_back(entry.path().filename().string());
  std::sort(left.begin(), left.end());
  CHECK(left == std::vector<std::string>{"c.csv", "ll.csv", "log.txt"});  // no temporary file left
}

TEST_CASE("ft-track --help says how a camera session calibrates and how to recalibrate") {
  const ToolRun r = run_tool("ft-track --help");
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("calibrated live"));
  CHECK_THAT(r.output, Catch::Contains("c recalibrates"));
  CHECK_THAT(r.output, Catch::Contains("--live-calibration"));
}

TEST_CASE("ft-track --vmc: an unreachable receiver never stops the tracking", "[shared]") {
  FACETRACK_REQUIRE_SHARED(demo, "video/talking-face.mp4");
  TempDir out;
  int closed_port = 0;
  {
    VmcReceiver probe;
    closed_port = probe.port();
  }
  const ToolRun r =
      run_tool(live_run(demo, out / "c.csv", "--max-frames 30 --vmc 127.0.0.1:" + std::to_string(closed_port)));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK(read_tracking_csv(out / "c.csv").frames.size() == 30);
}

TEST_CASE("ft-track: a bad HOST:PORT and options that contradict live output are usage errors (exit 2)", "[shared]") {
  FACETRACK_REQUIRE_SHARED(demo, "video/talking-face.mp4");
  TempDir out;
  const std::string csv = (out / "c.csv").string();
  for (const std::string bad : {"127.0.0.1:99999", "127.0.0.1:", ":39539", "127.0.0.1:port", "[::1"}) {
    const ToolRun r = run_tool(live_run(demo, out / "c.csv", "--max-frames 5 --vmc " + bad));
    INFO(bad << ": " << r.output);
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Catch::Contains("--vmc"));
  }
  const auto expect_usage = [&](const std::string& command, const std::string& message) {
    const ToolRun r = run_tool(command);
    INFO(command << "\n" << r.output);
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Catch::Contains(message));
  };
  expect_usage("ft-track --video " + demo.string() + " --csv " + csv + " --vmc 127.0.0.1", "--vmc needs --avatar");
  expect_usage("ft-track --video " + demo.string() + " --csv " + csv + " --gltf " + (out / "a.glb").string(),
               "--gltf needs --avatar");
  expect_usage(live_run(demo, out / "c.csv", "--vmc 127.0.0.1 --neutral-frame 3"), "--neutral-frame");
  expect_usage("ft-track --camera 0 --csv " + csv + " --realtime", "--realtime is for --video");
  CHECK_FALSE(fs::exists(out / "c.csv"));
}
