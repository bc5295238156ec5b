#include <catch2/catch.hpp>
#include <cstdio>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "facetrack/core/landmarks.hpp"
#include "facetrack/fit/response_map_regressor.hpp"
#include "facetrack/core/model_file.hpp"
#include "facetrack/models/shape_model.hpp"
#include "facetrack/models/texture_model.hpp"
#include "facetrack/models/texture_regressor.hpp"
#include "facetrack/track/face_model.hpp"
#include "run_tool.hpp"
#include "test_data.hpp"

using namespace facetrack;
using facetrack::testing::TempDir;

namespace {
using Run = facetrack::testing::ToolRun;
Run run(const std::string& arguments) {
  return facetrack::testing::run_tool(arguments);
}
bool make_small_dataset(const TempDir& dir, int n) {
  return facetrack::testing::make_small_dataset(dir.path(), n);
}
}  // namespace

TEST_CASE("ft-train --help lists its options") {
  const Run r = run("ft-train --help");
  CHECK(r.exit_code == 0);
  for (const char* option : {"--data", "--list", "--out", "--seed", "--skip-bad", "--shape-variance"})
    CHECK_THAT(r.output, Catch::Contains(option));
}

TEST_CASE("ft-train trains a model that ft-inspect reads and draws", "[shared]") {
  TempDir data;
  if (!make_small_dataset(data, 40)) return;
  TempDir out;
  const Run train = run("ft-train --data " + data.path().string() + " --out " + (out / "m.ftm").string());
  INFO(train.output);
  REQUIRE(train.exit_code == 0);
  CHECK_THAT(train.output, Catch::Contains("40 used, 0 skipped"));
  CHECK_THAT(train.output, Catch::Contains("shape model: 68 points"));
  const ModelFile file = ModelFile::load(out / "m.ftm");
  CHECK(ShapeModel::read(file).num_modes() > 3);
  CHECK(TextureModel::read(file).num_modes() > 3);
  // The texture regressor, over its own frame of the whole face.
  const TextureRegressor regressor = TextureRegressor::read(file);
  CHECK(regressor.num_points() == 68);
  CHECK(regressor.num_pixels() > TextureModel::read(file).num_pixels());
  CHECK(regressor.training_fits() > 40 * 2 * 5);
  CHECK_THAT(train.output, Catch::Contains("texture regressor: "));
  CHECK_THAT(train.output, Catch::Contains("\nfine texture regressor: ") && Catch::Contains("training fits, on "));
  CHECK_THAT(train.output, Catch::Contains("intensities + gradient histograms (4 px cells, 9 bins, weight 3) + the "
                                           "fitted shape (weight 10)"));
  CHECK(regressor.feature_options().gradient_histograms);
  CHECK(regressor.feature_options().shape_weight == 10.0);
  CHECK(regressor.num_features() > regressor.num_pixels() + 136);
  // The response maps' regressor, from the pipeline's own fits of the photos and their mirrors.
  const ResponseMapRegressor maps = ResponseMapRegressor::read(file);
  CHECK(maps.num_points() == 68);
  CHECK(maps.window() == 7);
  CHECK(maps.scale() == 2);
  CHECK(maps.training_fits() > 40);
  CHECK_THAT(train.output, Catch::Contains("response maps' regressor: 7 x 7 maps of the 68 landmarks at patch scale 3; "
                                           "its ") &&
                               Catch::Contains("corrected"));

  const Run inspect = run("ft-inspect " + (out / "m.ftm").string() + " --figures " + (out / "fig").string());
  INFO(inspect.output);
  CHECK(inspect.exit_code == 0);
  CHECK_THAT(inspect.output, Catch::Contains("features (intensities + gradient histograms"));
  CHECK(cv::imread((out / "fig" / "shape_model.png").string()).cols > 100);
  CHECK(cv::imread((out / "fig" / "texture_model.png").string()).cols > 100);

  // Only the initialiser, the start regressor and the texture regressor retrained, on top of
  // that model.
  const Run again = run("ft-train --data " + data.path().string() + " --base-model " + (out / "m.ftm").string() +
                        " --out " + (out / "m2.ftm").string());
  INFO(again.output);
  REQUIRE(again.exit_code == 0);
  CHECK_THAT(again.output, Catch::Contains("(from " + (out / "m.ftm").string() + ")"));
  const FaceModel base = FaceModel::load(out / "m.ftm"), retrained = FaceModel::load(out / "m2.ftm");
  CHECK(retrained.shape.mean() == base.shape.mean());
  CHECK(retrained.patches.num_scales() == base.patches.num_scales());
  CHECK_FALSE(retrained.fine_texture_regressor.empty());  // retrained with the texture regressor it follows
  CHECK_FALSE(retrained.response_map_regressor.empty());  // retrained on the fits of the new parts

  // The initialiser asked from it for a model with another shape model: its start regressor
  // (which predicts that shape model's parameters) cannot be, so the detector is run and a start
  // regressor trained afresh.
  REQUIRE_FALSE(base.start_regressor.empty());
  const Run other =
      run("ft-train --data " + data.path().string() + " --initialiser-from " + (out / "m.ftm").string() +
          " --shape-variance 0.9 --no-profile-views --no-fine-texture-regressor --no-response-map-regressor --out " +
          (out / "m3.ftm").string());
  INFO(other.output);
  REQUIRE(other.exit_code == 0);
  CHECK_THAT(other.output, Catch::Contains("belongs to another shape model, so the detector was run"));
  const FaceModel m3 = FaceModel::load(out / "m3.ftm");
  CHECK_FALSE(m3.start_regressor.empty());
  CHECK(m3.start_regressor.shape_modes() <= m3.shape.num_modes());
  CHECK(m3.fine_texture_regressor.empty());
  CHECK_FALSE(m3.texture_regressor.empty());

  // The regressor on the intensities alone, with its option.
  const Run intensities =
      run("ft-train --data " + data.path().string() + " --base-model " + (out / "m.ftm").string() +
          " --no-texture-regressor-histograms --texture-regressor-shape-weight 0 --no-fine-texture-regressor "
          "--no-response-map-regressor --out " +
          (out / "m5.ftm").string());
  INFO(intensities.output);
  REQUIRE(intensities.exit_code == 0);
  CHECK_THAT(intensities.output, Catch::Contains("training fits, on intensities in a "));
  const TextureRegressor plain_features = FaceModel::load(out / "m5.ftm").texture_regressor;
  CHECK_FALSE(plain_features.feature_options().gradient_histograms);
  CHECK(plain_features.feature_options().shape_weight == 0.0);
  CHECK(plain_features.num_features() == plain_features.num_pixels());

  // Without the texture regressor.
  const Run plain = run("ft-train --data " + data.path().string() + " --base-model " + (out / "m.ftm").string() +
                        " --no-texture-regressor --no-response-map-regressor --out " + (out / "m4.ftm").string());
  INFO(plain.output);
  REQUIRE(plain.exit_code == 0);
  CHECK_THAT(plain.output, Catch::Contains("texture regressor: none"));
  CHECK_THAT(plain.output, Catch::Contains("fine texture regressor: none"));  // it follows the first
  CHECK_THAT(plain.output, Catch::Contains("response maps' regressor: none"));
  CHECK(FaceModel::load(out / "m4.ftm").texture_regressor.empty());
  CHECK(FaceModel::load(out / "m4.ftm").fine_texture_regressor.empty());
}

TEST_CASE("ft-train refuses a bad --base-model before it loads any image") {
  TempDir dir;
  { std::ofstream(dir / "not-a-model.ftm") << "garbage"; }
  const Run r = run("ft-train --data " + dir.path().string() + " --base-model " + (dir / "not-a-model.ftm").string() +
                    " --out " + (dir / "out.ftm").string());
  CHECK(r.exit_code != 0);
  CHECK_THAT(r.output, Catch::Contains("not-a-model.ftm") && Catch::Contains("not a facetrack model"));
  CHECK_FALSE(std::filesystem::exists(dir / "out.ftm"));
}

TEST_CASE("ft-train reports bad files, and goes on only with --skip-bad", "[shared]") {
  TempDir data;
  if (!make_small_dataset(data, 12)) return;
  std::ofstream(data / "zz_bad.pts") << "1 2\n";
  std::ofstream(data / "zz_bad.jpg") << "x";
  TempDir out;
  const Run strict = run("ft-train --data " + data.path().string() + " --out " + (out / "m.ftm").string());
  CHECK(strict.exit_code == 1);
  CHECK_THAT(strict.output, Catch::Contains("ft-train: error:") && Catch::Contains("zz_bad.pts"));
  CHECK_FALSE(std::filesystem::exists(out / "m.ftm"));

  const Run lenient = run("ft-train --skip-bad --data " + data.path().string() + " --out " + (out / "m.ftm").string());
  INFO(lenient.output);
  CHECK(lenient.exit_code == 0);
  CHECK_THAT(lenient.output, Catch::Contains("12 used, 1 skipped") && Catch::Contains("zz_bad"));
}

TEST_CASE("ft-train refuses bad input with one clear line") {
  TempDir dir;
  SECTION("missing folder") {
    const Run r = run("ft-train --data " + (dir / "none").string() + " --out " + (dir / "m.ftm").string());
    CHECK(r.exit_code == 1);
    CHECK_THAT(r.output, Catch::Contains("none: dataset folder not found"));
  }
  SECTION("empty folder") {
    const Run r = run("ft-train --data " + dir.path().string() + " --out " + (dir / "m.ftm").string());
    CHECK(r.exit_code == 1);
    CHECK_THAT(r.output, Catch::Contains("no labelled images"));
  }
  SECTION("never overwrites a file that is not a model") {
    std::ofstream(dir / "precious.jpg") << "user data";
    write_pts(dir / "a.pts", Shape2D::Zero(68, 2));
    const Run r = run("ft-train --data " + dir.path().string() + " --out " + (dir / "precious.jpg").string());
    CHECK(r.exit_code == 1);
    CHECK_THAT(r.output, Catch::Contains("refusing to overwrite"));
    std::ifstream in(dir / "precious.jpg");
    std::string content;
    std::getline(in, content);
    CHECK(content == "user data");
  }
  SECTION("missing --out") {
    const Run r = run("ft-train --data " + dir.path().string());
    CHECK(r.exit_code == 2);
  }
  SECTION("a word not among an option's choices is refused with the choices") {
    const Run r =
        run("ft-train --data " + dir.path().string() + " --out " + (dir / "m.ftm").string() + " --texture-region ear");
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Catch::Contains("--texture-region: ear is not one of: eyes-lips,face"));
    CHECK_FALSE(std::filesystem::exists(dir / "m.ftm"));
  }
  SECTION("an option value its Options struct refuses is a usage error") {
    const Run r =
        run("ft-train --data " + dir.path().string() + " --out " + (dir / "m.ftm").string() + " --texture-variance 2");
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Catch::StartsWith("ft-train: error: ") && Catch::EndsWith("(see --help)\n"));
    CHECK_FALSE(std::filesystem::exists(dir / "m.ftm"));
    const Run cell = run("ft-train --data " + dir.path().string() + " --out " + (dir / "m.ftm").string() +
                         " --texture-regressor-cell 1");
    CHECK(cell.exit_code == 2);
    CHECK_THAT(cell.output, Catch::Contains("cell_size must be in [2, 64]"));
  }
  SECTION("ft-inspect on a file that is not a model") {
    std::ofstream(dir / "x.ftm") << "hello";
    const Run r = run("ft-inspect " + (dir / "x.ftm").string());
    CHECK(r.exit_code == 1);
    CHECK_THAT(r.output, Catch::Contains("not a facetrack model"));
  }
}
