#include <sys/stat.h>

#include <catch2/catch.hpp>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "facetrack/core/model_file.hpp"
#include "facetrack/core/results_csv.hpp"
#include "facetrack/models/shape_model.hpp"
#include "facetrack/track/profile_views.hpp"
#include "run_tool.hpp"
#include "test_data.hpp"

using namespace facetrack;
using namespace facetrack::testing;

namespace {

// A small model trained once (from 60 shared images) for all the ft-track tests.
const std::filesystem::path* small_model() {
  static TempDir dir;
  static bool trained = [] {
    std::filesystem::create_directories(dir / "data");
    if (!make_small_dataset(dir / "data", 60)) return false;
    // With profile views from the few turned faces among them, so that their sections are
    // written, read back and used by the ft-track tests below.
    const auto landmarks = shared_data("avatars/ict-face/ibug68_mean_neutral.txt");
    const ToolRun r = run_tool("ft-train --data " + (dir / "data").string() + " --out " + (dir / "m.ftm").string() +
                               " --patch-scales 25 40 --profile-min-faces 3" +
                               (landmarks ? " --landmarks-3d " + landmarks->string() : std::string()));
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    if (landmarks) {
      CHECK_THAT(r.output, Catch::Contains("profile views: yaw beyond"));
      const ModelFile file = ModelFile::load(dir / "m.ftm");
      CHECK(file.has(ProfileViews::kPositiveYawTag));
      CHECK(file.has(ProfileViews::kNegativeYawTag));
    }
    return true;
  }();
  static const std::filesystem::path path = dir / "m.ftm";
  return trained ? &path : nullptr;
}

std::string track(const std::filesystem::path& model, const std::string& images, const std::filesystem::path& csv) {
  // The 3D landmarks let ft-track choose a profile view for turned faces (the second pass).
  const auto landmarks = shared_data("avatars/ict-face/ibug68_mean_neutral.txt");
  return "ft-track --model " + model.string() + " --images " + images + " --csv " + csv.string() +
         (landmarks ? " --landmarks-3d " + landmarks->string() : std::string());
}

}  // namespace

TEST_CASE("ft-track finds the landmarks in real photos and writes one row per image", "[shared]") {
  const auto* model = small_model();
  if (!model) return;
  const auto dev = shared_data("data/300w-train-dev.txt");
  TempDir out;
  // The first ten dev images (not used by the small model).
  std::ofstream(out / "list.txt") << [&] {
    std::ifstream in(*dev);
    std::string name, text;
    for (int i = 0; i < 10 && std::getline(in, name); ++i) text += name + "\n";
    return text;
  }();
  const ToolRun r = run_tool(track(*model, (out / "list.txt").string(), out / "r.csv") + " --image-root " +
                             (dev->parent_path() / "300w-train").string() + " --overlay " + (out / "ov").string());
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const auto rows = read_image_results_csv(out / "r.csv");
  REQUIRE(rows.size() == 10);
  int found = 0;
  for (const auto& row : rows) found += row.success;
  CHECK(found >= 8);
  CHECK(std::filesystem::exists(out / "ov" / (std::filesystem::path(rows[0].file).stem().string() + ".overlay.jpg")));
}

TEST_CASE("ft-track gives failed rows or clear errors for bad input, never a crash", "[shared]") {
  const auto* model = small_model();
  if (!model) return;
  TempDir dir;
  SECTION("non-face, tiny, huge, grey, 16-bit and unreadable images") {
    std::filesystem::create_directories(dir / "in");
    cv::Mat noise(300, 400, CV_8UC3);
    cv::randu(noise, 0, 255);
    cv::imwrite((dir / "in" / "a_noise.png").string(), noise);
    cv::imwrite((dir / "in" / "b_tiny.png").string(), cv::Mat(3, 2, CV_8U, cv::Scalar(9)));
    cv::imwrite((dir / "in" / "c_huge.jpg").string(), cv::Mat(4000, 5000, CV_8U, cv::Scalar(90)));
    cv::imwrite((dir / "in" / "d_grey.png").string(), cv::Mat(200, 200, CV_8U, cv::Scalar(128)));
    cv::imwrite((dir / "in" / "e_deep.png").string(), cv::Mat(200, 200, CV_16U, cv::Scalar(40000)));
    std::ofstream(dir / "in" / "f_broken.jpg") << "not a jpeg";
    const ToolRun r = run_tool(track(*model, (dir / "in").string(), dir / "r.csv"));
    INFO(r.output);
    CHECK(r.exit_code == 0);
    CHECK_THAT(r.output, Catch::Contains("f_broken.jpg") && Catch::Contains("cannot decode"));
    const auto rows = read_image_results_csv(dir / "r.csv");
    REQUIRE(rows.size() == 6);
    for (const auto& row : rows) CHECK_FALSE(row.success);
  }
  SECTION("an empty folder") {
    std::filesystem::create_directories(dir / "empty");
    const ToolRun r = run_tool(track(*model, (dir / "empty").string(), dir / "r.csv"));
    CHECK(r.exit_code == 1);
    CHECK_THAT(r.output, Catch::Contains("no images"));
    CHECK_FALSE(std::filesystem::exists(dir / "r.csv"));
  }
  SECTION("a model file of the wrong kind") {
    cv::imwrite((dir / "x.png").string(), cv::Mat(50, 50, CV_8U, cv::Scalar(1)));
    const ToolRun r = run_tool(track(dir / "x.png", (dir / "x.png").string(), dir / "r.csv"));
    CHECK(r.exit_code == 1);
    CHECK_THAT(r.output, Catch::Contains("x.png") && Catch::Contains("not a facetrack model"));
  }
  SECTION("a model without patch experts") {
    ModelFile shape_only;
    ShapeModel::read(ModelFile::load(*model)).write(shape_only);
    shape_only.save(dir / "shape.ftm");
    cv::imwrite((dir / "x.png").string(), cv::Mat(50, 50, CV_8U, cv::Scalar(1)));
    const ToolRun r = run_tool(track(dir / "shape.ftm", (dir / "x.png").string(), dir / "r.csv"));
    CHECK(r.exit_code == 1);
    CHECK_THAT(r.output, Catch::Contains("shape.ftm") && Catch::Contains("no PTCH section"));
  }
  SECTION("an output that is an input, a usage error, an absurd thread count") {
    std::filesystem::create_directories(dir / "in");
    cv::imwrite((dir / "in" / "x.png").string(), cv::Mat(50, 50, CV_8U, cv::Scalar(1)));
    const std::string image = slurp(dir / "in" / "x.png");
    // The CSV over the image being read, spelled another way: refused, the image kept.
    const ToolRun same = run_tool(track(*model, (dir / "in").string(), dir / "in" / "." / "x.png"));
    CHECK(same.exit_code == 1);
    CHECK_THAT(same.output, Catch::Contains("--csv would write over an input (--images"));
    CHECK(slurp(dir / "in" / "x.png") == image);
    const ToolRun over_model = run_tool(track(*model, (dir / "in").string(), *model));
    CHECK(over_model.exit_code == 1);
    CHECK_THAT(over_model.output, Catch::Contains("(--model"));
    // The overlays into the images folder would be read as images next time.
    const ToolRun overlay =
        run_tool(track(*model, (dir / "in").string(), dir / "r.csv") + " --overlay " + (dir / "in").string());
    CHECK(overlay.exit_code == 1);
    CHECK_THAT(overlay.output, Catch::Contains("--overlay is a folder of the images"));
    const ToolRun unknown = run_tool(track(*model, (dir / "in").string(), dir / "r.csv") + " --bogus");
    CHECK(unknown.exit_code == 2);
    CHECK_THAT(unknown.output, Catch::StartsWith("ft-track: error: ") && Catch::Contains("--bogus"));
    CHECK(std::count(unknown.output.begin(), unknown.output.end(), '\n') == 1);
    const ToolRun threads = run_tool(track(*model, (dir / "in").string(), dir / "r.csv") + " --threads 100000");
    CHECK(threads.exit_code == 2);
    CHECK_THAT(threads.output, Catch::StartsWith("ft-track: error: --threads") && Catch::Contains("256"));
    const ToolRun descent =
        run_tool(track(*model, (dir / "in").string(), dir / "r.csv") + " --tracking-texture-descent steepest");
    CHECK(descent.exit_code == 2);
    CHECK_THAT(descent.output, Catch::Contains("steepest is not one of: auto,learned,project-out"));
    CHECK_FALSE(std::filesystem::exists(dir / "r.csv"));
  }
  SECTION("a CSV that cannot be written") {
    cv::imwrite((dir / "x.png").string(), cv::Mat(50, 50, CV_8U, cv::Scalar(1)));
    const ToolRun r = run_tool(track(*model, (dir / "x.png").string(), dir / "no" / "such" / "r.csv"));
    CHECK(r.exit_code == 1);
    CHECK_THAT(r.output, Catch::Contains("r.csv"));
  }
}

TEST_CASE("ft-track --help shows what a user needs first, the fitting knobs after it in advanced groups") {
  const ToolRun r = run_tool("ft-track --help");
  REQUIRE(r.exit_code == 0);
  const std::string& help = r.output;
  const auto at = [&](const std::string& text) {
    const std::size_t position = help.find(text);
    INFO(text);
    CHECK(position != std::string::npos);
    return position;
  };
  const std::size_t first_group = at("[Option Group: ");
  for (const char* main :
       {"--model", "--images", "--video", "--camera", "--csv", "--overlay", "--avatar", "--render", "--config"})
    CHECK(at(std::string("  ") + main + " ") < first_group);
  for (const char* group : {"Still-image fit (advanced)", "Video fit after a detection (advanced)",
                            "Video fit from the previous frame (advanced)"})
    CHECK(at(group) >= first_group);
  for (const char* knob :
       {"--windows", "--prior-weight", "--detection-texture-descent", "--tracking-iterations", "--min-confidence",
        "--own-texture-weight", "--rotated-search", "--no-hog-fallback", "--neutral-frame"})
    CHECK(at(knob) > first_group);
  // --prior-weight is the still-image fit's alone; the animation prior's weight has its own name.
  CHECK(at("--animation-prior-weight") > at("Animation (videos with --avatar)"));
  CHECK(help.find("--prior-weight,") == std::string::npos);
}

TEST_CASE("ft-track reads its options from a --config file, and refuses a bad one", "[shared]") {
  FACETRACK_REQUIRE_SHARED(
      image, "data/300w-train/" + [] {
        const auto list = shared_data("data/300w-train-dev.txt");
        std::string name;
        if (list) std::getline(std::ifstream(*list), name);
        return name;
      }() + ".jpg");
  TempDir dir;
  const std::string base = "ft-track --images " + image.string() + " --csv ";
  // The same settings given on the command line and in a file give the same fit.
  const ToolRun given = run_tool(base + (dir / "given.csv").string() + " --method clm --windows 9 7 --prior-weight 1");
  INFO(given.output);
  REQUIRE(given.exit_code == 0);
  std::ofstream(dir / "fit.toml") << "# the plain CLM, wider\nmethod = \"clm\"\nwindows = [9, 7]\nprior-weight = 1\n";
  const ToolRun from_file = run_tool(base + (dir / "file.csv").string() + " --config " + (dir / "fit.toml").string());
  INFO(from_file.output);
  REQUIRE(from_file.exit_code == 0);
  CHECK(slurp(dir / "file.csv") == slurp(dir / "given.csv"));
  const ToolRun defaults = run_tool(base + (dir / "default.csv").string());
  REQUIRE(defaults.exit_code == 0);
  CHECK(slurp(dir / "default.csv") != slurp(dir / "given.csv"));
  // The command line wins over the file.
  const ToolRun both = run_tool(base + (dir / "both.csv").string() + " --config " + (dir / "fit.toml").string() +
                                " --method clm+aam --windows 7 5 --prior-weight 1.5");
  REQUIRE(both.exit_code == 0);
  CHECK(slurp(dir / "both.csv") == slurp(dir / "default.csv"));
  // A misspelt option, a bad value, a missing file, a folder, a pipe: usage errors in one line.
  std::ofstream(dir / "typo.toml") << "prior-wieght = 1\n";
  std::ofstream(dir / "even.toml") << "windows = [8]\n";
  REQUIRE(::mkfifo((dir / "config.fifo").c_str(), 0600) == 0);  // read, it would block forever
  for (const auto& [file, message] :
       {std::pair{dir / "typo.toml", "prior-wieght"}, std::pair{dir / "even.toml", "window sizes must be odd"},
        std::pair{dir / "none.toml", "none.toml: no such file"}, std::pair{dir.path(), "is a folder"},
        std::pair{dir / "config.fifo", "config.fifo: is not a regular file"}}) {
    const ToolRun bad = run_tool(base + (dir / "bad.csv").string() + " --config " + file.string());
    INFO(bad.output);
    CHECK(bad.exit_code == 2);
    CHECK_THAT(bad.output, Catch::StartsWith("ft-track: error: ") && Catch::Contains(message));
    CHECK(std::count(bad.output.begin(), bad.output.end(), '\n') == 1);
  }
  CHECK_FALSE(std::filesystem::exists(dir / "bad.csv"));
}
