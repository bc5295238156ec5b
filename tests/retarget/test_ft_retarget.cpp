// ft-retarget end to end: a synthetic tracking CSV of the ICT avatar's own landmarks.

#include <catch2/catch.hpp>
#include <cstdio>
#include <fstream>
#include <opencv2/videoio.hpp>
#include <random>

#include "facetrack/core/tracking_csv.hpp"
#include "facetrack/retarget/avatar.hpp"
#include "facetrack/retarget/gltf_animation.hpp"
#include "facetrack/core/geometry3d.hpp"
#include "run_tool.hpp"
#include "test_data.hpp"

using namespace facetrack;
using facetrack::testing::slurp;
using facetrack::testing::TempDir;

namespace {

using Run = facetrack::testing::ToolRun;
Run run(const std::string& arguments) {
  return facetrack::testing::run_tool(arguments);
}

// Rows of the avatar's own landmarks, seen at 10 px per cm, at these frame numbers (timestamps
// frame / 24 s).
TrackingCsv avatar_rows(const Avatar& avatar, const std::vector<int>& frames) {
  TrackingCsv csv;
  for (int frame : frames) {
    FrameResult f;
    f.frame = frame;
    f.timestamp = frame / 24.0;
    f.success = true;
    f.confidence = 0.9;
    WeakPerspectivePose pose;
    pose.scale = 10;
    pose.translation = Eigen::Vector2d(160, 120);
    f.shape = pose.project(avatar.landmarks(Eigen::VectorXd::Zero(avatar.num_blendshapes())));
    csv.frames.push_back(f);
  }
  return csv;
}

std::vector<int> frames_up_to(int count) {
  std::vector<int> frames(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) frames[static_cast<std::size_t>(i)] = i;
  return frames;
}

// Every name in `folder`, hidden ones too.
std::vector<std::string> names_in(const std::filesystem::path& folder) {
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(folder)) names.push_back(entry.path().filename());
  std::sort(names.begin(), names.end());
  return names;
}

}  // namespace

TEST_CASE("ft-retarget --help lists its options") {
  const Run r = run("ft-retarget --help");
  CHECK(r.exit_code == 0);
  for (const char* option : {"--landmarks", "--avatar", "--csv", "--render", "--video", "--gltf", "--neutral-frame",
                             "--prior", "--no-prior", "--prior-weight", "--include-gaze", "--exclude-shapes"})
    CHECK_THAT(r.output, Catch::Contains(option));
}

TEST_CASE("ft-retarget writes the CSV, the glTF animation and the video; bad input is one line", "[shared]") {
  FACETRACK_REQUIRE_SHARED(root, "avatars/ict-face/ict-face.glb");
  const Avatar avatar = load_avatar(root);
  TempDir dir;
  TrackingCsv csv;
  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0.0, 0.3);
  const int jaw = avatar.find("jawOpen");
  for (int t = 0; t < 48; ++t) {
    FrameResult f;
    f.frame = t;
    f.timestamp = t / 24.0;
    f.success = t != 30;
    f.confidence = 0.9;
    Eigen::VectorXd b = Eigen::VectorXd::Zero(avatar.num_blendshapes());
    b(jaw) = t < 12 ? 0.0 : 0.6 * std::pow(std::sin((t - 12) * 0.2), 2);
    WeakPerspectivePose pose;
    pose.scale = 10;
    pose.rotation = Eigen::Vector3d(0, t < 12 ? 0.0 : 0.2 * std::sin(t * 0.1), 0);
    pose.translation = Eigen::Vector2d(160, 120);
    if (f.success) {
      f.shape = pose.project(avatar.landmarks(b));
      for (Eigen::Index i = 0; i < f.shape.size(); ++i) f.shape.data()[i] += noise(rng);
    }
    csv.frames.push_back(f);
  }
  write_tracking_csv(dir / "track.csv", csv);

  const std::string base = "ft-retarget --landmarks " + (dir / "track.csv").string() + " --avatar " + root.string();
  const Run r = run(base + " --csv " + (dir / "out.csv").string() + " --gltf " + (dir / "out.glb").string() +
                    " --render " + (dir / "out.mp4").string());
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const TrackingCsv out = read_tracking_csv(dir / "out.csv");
  CHECK(out.coefficient_names == avatar.names());
  REQUIRE(out.frames.size() == 48);
  CHECK_FALSE(out.frames[30].success);
  // jawOpen follows the truth.
  double error = 0;
  int count = 0;
  for (const auto& f : out.frames) {
    if (!f.success) continue;
    const double truth = f.frame < 12 ? 0.0 : 0.6 * std::pow(std::sin((f.frame - 12) * 0.2), 2);
    error += std::abs(f.coefficients[static_cast<std::size_t>(jaw)] - truth);
    ++count;
  }
  CHECK(error / count < 0.08);
  // The glTF keyframes are the CSV's successful rows.
  const MorphAnimation animation = read_gltf_animation(dir / "out.glb");
  REQUIRE(animation.times.size() == 47);
  CHECK(animation.weights(40, jaw) == Approx(out.frames[41].coefficients[static_cast<std::size_t>(jaw)]).margin(1e-6));
  cv::VideoCapture video((dir / "out.mp4").string());
  REQUIRE(video.isOpened());
  CHECK(video.get(cv::CAP_PROP_FRAME_COUNT) == 48);

  // Shapes left out of the solve are written as 0 (without the prior, which covers other shapes).
  const Run excluded = run(base + " --no-prior --exclude-shapes eyeLook jaw --csv " + (dir / "nojaw.csv").string());
  INFO(excluded.output);
  REQUIRE(excluded.exit_code == 0);
  for (const auto& f : read_tracking_csv(dir / "nojaw.csv").frames)
    if (f.success) CHECK(f.coefficients[static_cast<std::size_t>(jaw)] == 0.0);
  // A CSV without timestamps (all 0): the rows get frame / fps, and stderr says so.
  TrackingCsv untimed = csv;
  for (auto& f : untimed.frames) f.timestamp = 0.0;
  write_tracking_csv(dir / "untimed.csv", untimed);
  const Run timed = run("ft-retarget --landmarks " + (dir / "untimed.csv").string() + " --avatar " + root.string() +
                        " --no-prior --fps 24 --csv " + (dir / "timed.csv").string());
  INFO(timed.output);
  REQUIRE(timed.exit_code == 0);
  CHECK_THAT(timed.output, Catch::Contains("timestamps are absent, so frame / 24 fps is used"));
  const TrackingCsv retimed = read_tracking_csv(dir / "timed.csv");
  REQUIRE(retimed.frames.size() == 48);
  CHECK(retimed.frames[12].timestamp == Approx(12 / 24.0).margin(1e-6));
  // The shipped prior leaves out other shapes than these: refused in one line.
  const Run mismatched = run(base + " --exclude-shapes eyeLook jaw --csv " + (dir / "x.csv").string());
  CHECK(mismatched.exit_code == 1);
  CHECK_THAT(mismatched.output,
             Catch::Contains("ft-retarget: error: ") && Catch::Contains("the animation prior models 'jawForward'"));

  const Run missing = run("ft-retarget --landmarks " + (dir / "out.csv").string() + " --avatar " +
                          (dir / "nope.glb").string() + " --csv " + (dir / "x.csv").string());
  CHECK(missing.exit_code == 1);
  CHECK_THAT(missing.output,
             Catch::StartsWith("ft-retarget: error: ") && Catch::Contains("nope.glb: avatar not found"));
  std::ofstream(dir / "bad.csv") << "frame,x_0\n1,2\n";
  const Run bad = run("ft-retarget --landmarks " + (dir / "bad.csv").string() + " --csv " + (dir / "x.csv").string());
  CHECK(bad.exit_code == 1);
  CHECK_THAT(bad.output, Catch::Contains("ft-retarget: error: ") && Catch::Contains("bad.csv:1: not a tracking CSV"));

  // An output that is an input, by another name, is refused before any work; the input is kept.
  const std::string before = slurp(dir / "track.csv");
  const Run same = run(base + " --csv " + (dir / "." / "track.csv").string());
  CHECK(same.exit_code == 1);
  CHECK_THAT(same.output, Catch::Contains("--csv would write over an input (--landmarks"));
  CHECK(slurp(dir / "track.csv") == before);
  const Run twice = run(base + " --csv " + (dir / "o.mp4").string() + " --render " + (dir / "o.mp4").string());
  CHECK(twice.exit_code == 1);
  CHECK_THAT(twice.output, Catch::Contains("would write over another output (--csv"));
  CHECK_FALSE(std::filesystem::exists(dir / "o.mp4"));
  const Run nan_fps = run(base + " --fps nan --csv " + (dir / "x.csv").string());
  CHECK(nan_fps.exit_code == 2);
  CHECK_THAT(nan_fps.output, Catch::Contains("--fps must be in [0, 1000]"));
  const Run nothing = run(base);
  CHECK(nothing.exit_code == 2);
  CHECK_THAT(nothing.output, Catch::Contains("nothing to write") && Catch::EndsWith("(see --help)\n"));
  const Run both = run(base + " --no-prior --prior p.ftm --csv " + (dir / "x.csv").string());
  CHECK(both.exit_code == 2);
  CHECK_THAT(both.output, Catch::Contains("contradict"));
  const Run not_video = run(base + " --render " + (dir / "v.mp4").string() + " --video " + (dir / "bad.csv").string());
  CHECK(not_video.exit_code == 1);
  CHECK_THAT(not_video.output, Catch::StartsWith("ft-retarget: error: ") && Catch::Contains("bad.csv: cannot open"));
  // A landmark that is no pixel coordinate (it used to reach the solver and flood the output).
  std::string huge = slurp(dir / "track.csv");
  const std::size_t row = huge.find('\n') + 1;
  const std::size_t x0 = huge.find(',', huge.find(',', huge.find(',', huge.find(',', row) + 1) + 1) + 1) + 1;
  huge.replace(x0, huge.find(',', x0) - x0, "1e300");
  std::ofstream(dir / "huge.csv") << huge;
  const Run absurd =
      run("ft-retarget --landmarks " + (dir / "huge.csv").string() + " --csv " + (dir / "x.csv").string());
  CHECK(absurd.exit_code == 1);
  CHECK_THAT(absurd.output, Catch::Contains("huge.csv:2: column x_0: '1e300' is not a pixel coordinate"));
}

// Issue 20's findings, each with its minimised input.
TEST_CASE("ft-retarget: a timestamp of 1e17 is no crash: the times become frame / fps", "[shared]") {
  FACETRACK_REQUIRE_SHARED(root, "avatars/ict-face/ict-face.glb");
  const Avatar avatar = load_avatar(root);
  TempDir dir;
  TrackingCsv csv = avatar_rows(avatar, {0});
  csv.frames[0].timestamp = 1e17;  // one row is enough
  write_tracking_csv(dir / "t.csv", csv);
  for (const char* prior : {"", " --no-prior"}) {
    const Run r = run("ft-retarget --landmarks " + (dir / "t.csv").string() + " --avatar " + root.string() + prior +
                      " --csv " + (dir / "o.csv").string());
    INFO(r.output);
    CHECK(r.exit_code == 0);
    CHECK_THAT(r.output, Catch::Contains("timestamps are out of range: 1e+17 s at frame 0"));
    CHECK(read_tracking_csv(dir / "o.csv").frames.at(0).timestamp == 0.0);
  }
}

TEST_CASE("ft-retarget: frame numbers that jump to 1,000,000 are refused for --render, in one line", "[shared]") {
  FACETRACK_REQUIRE_SHARED(root, "avatars/ict-face/ict-face.glb");
  const Avatar avatar = load_avatar(root);
  TempDir dir;
  write_tracking_csv(dir / "t.csv", avatar_rows(avatar, {0, 1, 1'000'000}));
  std::ofstream(dir / "o.csv") << "previous\n";
  const Run r = run("ft-retarget --landmarks " + (dir / "t.csv").string() + " --avatar " + root.string() +
                    " --no-prior --csv " + (dir / "o.csv").string() + " --render " + (dir / "o.mp4").string());
  INFO(r.output);
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.output, Catch::StartsWith("ft-retarget: error: " + (dir / "t.csv").string() +
                                         ": the frame numbers leave 999998 frames without a row"));
  CHECK(std::count(r.output.begin(), r.output.end(), '\n') == 1);
  CHECK(slurp(dir / "o.csv") == "previous\n");
  CHECK(names_in(dir.path()) == std::vector<std::string>{"o.csv", "t.csv"});
  // With the video the render is the video's frames, however the CSV counts.
}

TEST_CASE("ft-retarget: duplicated frames blame the input CSV, not the output", "[shared]") {
  FACETRACK_REQUIRE_SHARED(root, "avatars/ict-face/ict-face.glb");
  const Avatar avatar = load_avatar(root);
  TempDir dir;
  write_tracking_csv(dir / "t.csv", avatar_rows(avatar, {0, 1, 1}));
  const Run r = run("ft-retarget --landmarks " + (dir / "t.csv").string() + " --avatar " + root.string() +
                    " --no-prior --gltf " + (dir / "o.glb").string());
  INFO(r.output);
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.output, Catch::StartsWith("ft-retarget: error: " + (dir / "t.csv").string() +
                                         ": frame 1 follows frame 1: frame numbers must increase"));
  CHECK_THAT(r.output, !Catch::Contains("o.glb"));
  CHECK_FALSE(std::filesystem::exists(dir / "o.glb"));
}

TEST_CASE("ft-retarget: stopped while rendering, it keeps every old output and leaves no temporary file", "[shared]") {
  FACETRACK_REQUIRE_SHARED(root, "avatars/ict-face/ict-face.glb");
  const Avatar avatar = load_avatar(root);
  TempDir dir;
  // 24 rows, then one at frame 15000: the render draws 15,001 frames, which takes seconds.
  std::vector<int> frames = frames_up_to(24);
  frames.push_back(15'000);
  write_tracking_csv(dir / "t.csv", avatar_rows(avatar, frames));
  std::ofstream(dir / "o.csv") << "previous csv\n";
  std::ofstream(dir / "o.glb") << "previous glb\n";
  // The CSV and the glTF are complete once the render starts; the signal comes then.
  const std::string tool = std::string(FACETRACK_BIN_DIR) + "/ft-retarget --landmarks " + (dir / "t.csv").string() +
                           " --avatar " + root.string() + " --no-prior --csv " + (dir / "o.csv").string() + " --gltf " +
                           (dir / "o.glb").string() + " --render " + (dir / "o.mp4").string();
  const std::string log = (dir.path().parent_path() / (dir.path().filename().string() + ".log")).string();
  const std::string script = tool + " >" + log + " 2>&1 & pid=$!; for i in $(seq 1200); do grep -q rendering " + log +
                             " && break; sleep 0.05; done; kill -TERM $pid; wait $pid; echo $?";
  const Run r = facetrack::testing::run_shell(script);
  INFO(r.output << slurp(log));
  CHECK_THAT(slurp(log), Catch::Contains("rendering"));
  CHECK_THAT(r.output, Catch::EndsWith("143\n"));  // ended by the signal (128 + 15), not finished
  CHECK(slurp(dir / "o.csv") == "previous csv\n");
  CHECK(slurp(dir / "o.glb") == "previous glb\n");
  CHECK(names_in(dir.path()) == std::vector<std::string>{"o.csv", "o.glb", "t.csv"});
  std::filesystem::remove(log);
}
