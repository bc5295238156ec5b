// The texture regressor's value type: prediction and its model file sections.

#include <catch2/catch.hpp>
#include <limits>

#include "facetrack/error.hpp"
#include "facetrack/model_file.hpp"
#include "facetrack/shape_model_training.hpp"
#include "facetrack/texture_model_training.hpp"
#include "facetrack/texture_regressor.hpp"
#include "model_fixtures.hpp"
#include "test_data.hpp"

using namespace facetrack;
using namespace facetrack::testing;

namespace {

// A frame of the whole face at a small scale, with a made-up mean texture (no modes).
TextureModel small_frame() {
  const ShapeModel shape = train_shape_model(synthetic_training_shapes(50, 3));
  TextureModelTrainingOptions options;
  options.region = TextureRegion::Face;
  options.frame_inter_ocular = 10.0;
  const TextureModel frame = make_texture_frame(shape, options);
  const Eigen::VectorXf mean = Eigen::VectorXf::LinSpaced(frame.num_pixels(), -1.0f, 1.0f);
  return TextureModel(frame.warp(), frame.mask_pixels(), mean, Eigen::MatrixXf(frame.num_pixels(), 0),
                      Eigen::VectorXf());
}

// Weights (pixels + 1) x 136 with a bias row, and one variance per output.
TextureRegressor small_regressor(const TextureModel& frame) {
  const int rows = frame.num_pixels() + 1;
  Eigen::MatrixXf weights(rows, 136);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < 136; ++c) weights(r, c) = 1e-3f * static_cast<float>((r * 7 + c * 3) % 11 - 5);
  return TextureRegressor(frame, weights, Eigen::VectorXf::LinSpaced(136, 0.5f, 1.0f), 42);
}

}  // namespace

TEST_CASE("texture regressor: the prediction is the linear map plus the bias, per landmark") {
  const TextureModel frame = small_frame();
  const TextureRegressor regressor = small_regressor(frame);
  REQUIRE(regressor.num_pixels() == frame.num_pixels());
  REQUIRE(regressor.num_points() == 68);
  const Eigen::VectorXd residual = Eigen::VectorXd::LinSpaced(regressor.num_pixels(), 2.0, -1.0);
  const Shape2D d = regressor.predict(residual);
  REQUIRE(d.rows() == 68);
  for (int i : {0, 30, 67})
    for (int axis = 0; axis < 2; ++axis) {
      const int output = 2 * i + axis;
      double expected = regressor.weights()(regressor.num_pixels(), output);
      for (int p = 0; p < regressor.num_pixels(); ++p) expected += regressor.weights()(p, output) * residual(p);
      CHECK(d(i, axis) == Approx(expected).margin(1e-5));
    }
  CHECK_THROWS_AS(regressor.predict(Eigen::VectorXd::Zero(4)), Error);
}

TEST_CASE("texture regressor: round trip through a model file, and bad data refused") {
  const TextureModel frame = small_frame();
  const TextureRegressor regressor = small_regressor(frame);
  TempDir dir;
  ModelFile file;
  regressor.write(file);
  file.save(dir / "r.ftm");
  const TextureRegressor back = TextureRegressor::read(ModelFile::load(dir / "r.ftm"));
  CHECK(back.weights() == regressor.weights());
  CHECK(back.residual_variance() == regressor.residual_variance());
  CHECK(back.training_fits() == 42);
  CHECK(back.texture().mask_pixels() == frame.mask_pixels());
  CHECK(back.texture().mean() == frame.mean());

  // Sizes and numbers the constructor refuses.
  const Eigen::Index rows = frame.num_pixels() + 1;
  const Eigen::VectorXf ones = Eigen::VectorXf::Ones(136);
  CHECK_THROWS_AS(TextureRegressor(frame, Eigen::MatrixXf::Zero(rows - 1, 136), ones), Error);  // not the frame's
  CHECK_THROWS_AS(TextureRegressor(frame, Eigen::MatrixXf::Zero(rows, 134), Eigen::VectorXf::Ones(134)), Error);
  CHECK_THROWS_AS(TextureRegressor(frame, Eigen::MatrixXf::Zero(rows, 136), Eigen::VectorXf::Ones(4)), Error);
  CHECK_THROWS_AS(TextureRegressor(frame, Eigen::MatrixXf::Zero(rows, 136), Eigen::VectorXf::Zero(136)), Error);
  CHECK_THROWS_AS(TextureRegressor(TextureModel(), Eigen::MatrixXf::Zero(rows, 136), ones), Error);
  Eigen::MatrixXf not_finite = Eigen::MatrixXf::Zero(rows, 136);
  not_finite(2, 3) = std::numeric_limits<float>::infinity();
  CHECK_THROWS_AS(TextureRegressor(frame, not_finite, ones), Error);
  CHECK(TextureRegressor().empty());

  // A file with the frame (or without) and a TXRG of the given sizes.
  const auto file_with = [&](bool with_frame, Eigen::Index weight_rows, Eigen::Index variances) {
    ModelFile f;
    if (with_frame) frame.write(f, "TXRF");
    ByteWriter payload;
    payload.i32(1);
    payload.matrix_f32(Eigen::MatrixXf::Zero(weight_rows, 136));
    payload.matrix_f32(Eigen::MatrixXf::Ones(variances, 1));
    f.add(make_tag("TXRG"), TextureRegressor::kSectionVersion, payload);
    return f;
  };
  CHECK_NOTHROW(TextureRegressor::read(file_with(true, rows, 136)));
  CHECK_THROWS_AS(TextureRegressor::read(file_with(false, rows, 136)), Error);
  CHECK_THROWS_WITH(TextureRegressor::read(file_with(true, rows, 4)), Catch::Contains("residual variances"));
  CHECK_THROWS_WITH(TextureRegressor::read(file_with(true, rows + 3, 136)), Catch::Contains("TXRF"));
  // A newer section version.
  ModelFile newer;
  frame.write(newer, "TXRF");
  ByteWriter short_payload;
  short_payload.i32(1);
  newer.add(make_tag("TXRG"), TextureRegressor::kSectionVersion + 1, short_payload);
  CHECK_THROWS_WITH(TextureRegressor::read(newer), Catch::Contains("newer"));
  // A truncated section.
  ModelFile truncated;
  frame.write(truncated, "TXRF");
  truncated.add(make_tag("TXRG"), TextureRegressor::kSectionVersion, short_payload);
  CHECK_THROWS_AS(TextureRegressor::read(truncated), Error);
}
