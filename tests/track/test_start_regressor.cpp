#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "facetrack/core/error.hpp"
#include "facetrack/core/evaluation.hpp"
#include "facetrack/core/model_file.hpp"
#include "facetrack/models/shape_model_training.hpp"
#include "facetrack/track/start_regressor.hpp"
#include "model_fixtures.hpp"
#include "synthetic_faces.hpp"
#include "test_data.hpp"

using namespace facetrack;
using namespace facetrack::testing;

namespace {

// Blob faces whose starts are the truth's pose moved by a known error (as a detector's box
// would be): 12% too large, turned 8 degrees and shifted by a fifth of the face.
struct Scene {
  ShapeModel model;
  std::vector<LabelledImage> images;
  std::vector<StartTrainingFace> faces;
};

ShapeParameters misplaced_start(const ShapeModel& model, const Shape2D& truth, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const SimilarityTransform pose = align_similarity(model.mean_shape(), truth);
  const SimilarityTransform error =
      SimilarityTransform::from_scale_rotation(1.0 + 0.12 * u(rng), 0.14 * u(rng), 0.25 * u(rng), 0.25 * u(rng));
  return {Eigen::VectorXd(), pose * error};
}

Scene make_scene(int n, unsigned seed) {
  Scene scene;
  scene.model = synthetic_shape_model(200, 31);
  scene.images = synthetic_blob_faces(scene.model, n, seed);
  std::mt19937 rng(seed + 1);
  for (const auto& image : scene.images)
    scene.faces.push_back({&image, misplaced_start(scene.model, image.shape, rng)});
  return scene;
}

StartRegressorOptions small_options() {
  StartRegressorOptions options;
  options.global_stages = 2;
  options.local_stages = 1;
  options.shape_modes = 6;
  options.starts_per_face = 3;
  options.mirroring.enabled = false;  // the blob faces are not symmetric in their labels
  return options;
}

double mean_nme(const std::vector<LabelledImage>& images, const std::vector<ShapeParameters>& estimates,
                const ShapeModel& model) {
  double sum = 0.0;
  for (std::size_t i = 0; i < images.size(); ++i)
    sum += inter_ocular_nme(model.instance(estimates[i].params, estimates[i].pose), images[i].shape);
  return sum / static_cast<double>(images.size());
}

}  // namespace

TEST_CASE("start regressor: trained on misplaced starts, it moves unseen starts most of the way to the truth") {
  const Scene train = make_scene(120, 5);
  StartRegressorSummary summary;
  const StartRegressor regressor = train_start_regressor(train.faces, train.model, small_options(), &summary);
  REQUIRE(regressor.num_stages() == 3);
  CHECK(regressor.num_stages(StartRegressorStage::Kind::Local) == 1);
  REQUIRE(summary.held_out_nme.size() == 4);
  CHECK(summary.held_out_nme.back() < summary.held_out_nme.front());

  // Unseen faces, with the same kind of start error.
  Scene test = make_scene(40, 77);
  std::vector<ShapeParameters> before, after;
  for (const auto& face : test.faces) {
    before.push_back(face.start);
    after.push_back(regressor.refine(face.image->image, face.start, train.model));
  }
  const double nme_before = mean_nme(test.images, before, train.model);
  const double nme_after = mean_nme(test.images, after, train.model);
  INFO("start NME " << nme_before << " -> " << nme_after);
  CHECK(nme_before > 0.10);
  CHECK(nme_after < 0.5 * nme_before);
  CHECK(after.front().params.size() == train.model.num_modes());
}

TEST_CASE("start regressor: an empty one leaves the start alone") {
  const ShapeModel model = synthetic_shape_model(50, 3);
  const StartRegressor empty;
  const ShapeParameters start{Eigen::VectorXd(), SimilarityTransform{50.0, 0.0, 60.0, 70.0}};
  const ShapeParameters out = empty.refine(cv::Mat(120, 120, CV_8U, cv::Scalar(0)), start, model);
  CHECK(out.pose.tx == 60.0);
  CHECK(out.params.size() == 0);
}

TEST_CASE("start regressor: round trip through a model file, and corrupt sections refused") {
  const Scene train = make_scene(40, 9);
  StartRegressorOptions options = small_options();
  options.ridge_candidates = {1e-2};
  const StartRegressor regressor = train_start_regressor(train.faces, train.model, options);
  TempDir dir;
  ModelFile file;
  regressor.write(file);
  file.save(dir / "r.ftm");
  const StartRegressor back = StartRegressor::read(ModelFile::load(dir / "r.ftm"));
  REQUIRE(back.num_stages() == regressor.num_stages());
  for (int s = 0; s < back.num_stages(); ++s) {
    CHECK(back.stages()[s].kind == regressor.stages()[s].kind);
    CHECK(back.stages()[s].crop_size == regressor.stages()[s].crop_size);
    CHECK(back.stages()[s].weights == regressor.stages()[s].weights);
  }
  const auto& face = train.faces.front();
  const ShapeParameters a = regressor.refine(face.image->image, face.start, train.model);
  const ShapeParameters b = back.refine(face.image->image, face.start, train.model);
  CHECK(a.pose.tx == b.pose.tx);
  CHECK(a.params == b.params);

  // A stage whose matrix does not match its crop.
  std::vector<StartRegressorStage> stages = regressor.stages();
  stages.front().weights = Eigen::MatrixXf::Zero(10, 10);
  CHECK_THROWS_AS(StartRegressor(train.model.num_points(), regressor.shape_modes(), stages), Error);
  // A crop transform of an absurd scale (finite, so only a range check finds it).
  std::vector<StartRegressorStage> absurd = regressor.stages();
  absurd.front().model_to_crop.b = -5e306;
  ModelFile absurd_file;
  StartRegressor(train.model.num_points(), regressor.shape_modes(), absurd).write(absurd_file);
  CHECK_THROWS_WITH(StartRegressor::read(absurd_file), Catch::Contains("bad crop transform"));
  // A newer section version.
  ModelFile newer;
  ByteWriter payload;
  payload.i32(68);
  newer.add(StartRegressor::kSectionTag, StartRegressor::kSectionVersion + 1, payload);
  CHECK_THROWS_WITH(StartRegressor::read(newer), Catch::Contains("newer"));
  // A truncated section.
  ModelFile truncated;
  ByteWriter short_payload;
  short_payload.i32(68);
  short_payload.i32(6);
  truncated.add(StartRegressor::kSectionTag, StartRegressor::kSectionVersion, short_payload);
  CHECK_THROWS_AS(StartRegressor::read(truncated), Error);
}

TEST_CASE("start regressor options: invalid values are refused") {
  StartRegressorOptions options;
  options.crop_size = 60;
  CHECK_THROWS_AS(options.validate(), Error);
  options = {};
  options.global_stages = options.local_stages = 0;
  CHECK_THROWS_AS(options.validate(), Error);
  options = {};
  options.ridge_candidates = {};
  CHECK_THROWS_AS(options.validate(), Error);
  CHECK_NOTHROW(StartRegressorOptions{}.validate());
}
