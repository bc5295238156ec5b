// The texture regressor's value type: its features, prediction and model file sections.

#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

#include "facetrack/core/error.hpp"
#include "facetrack/core/landmarks.hpp"
#include "facetrack/core/model_file.hpp"
#include "facetrack/models/shape_model_training.hpp"
#include "facetrack/models/texture_model_training.hpp"
#include "facetrack/models/texture_regressor.hpp"
#include "model_fixtures.hpp"
#include "test_data.hpp"

using namespace facetrack;
using namespace facetrack::testing;

namespace {

// A frame of the whole face at a small scale, with a made-up mean texture (no modes).
TextureModel small_frame() {
  const ShapeModel shape = synthetic_shape_model(50, 3);
  TextureModelTrainingOptions options;
  options.region = TextureRegion::Face;
  options.frame_inter_ocular = 10.0;
  const TextureModel frame = make_texture_frame(shape, options);
  const Eigen::VectorXf mean = Eigen::VectorXf::LinSpaced(frame.num_pixels(), -1.0f, 1.0f);
  return TextureModel(frame.warp(), frame.mask_pixels(), mean, Eigen::MatrixXf(frame.num_pixels(), 0),
                      Eigen::VectorXf());
}

TextureFeatureOptions intensities_only() {
  TextureFeatureOptions features;
  features.gradient_histograms = false;
  features.shape_weight = 0.0;
  return features;
}

// Weights (features + 1) x 136 with a bias row, and one variance per output.
TextureRegressor small_regressor(const TextureModel& frame, const TextureFeatureOptions& features) {
  const int rows = TextureRegressor::num_features(frame, features) + 1;
  Eigen::MatrixXf weights(rows, 136);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < 136; ++c) weights(r, c) = 1e-3f * static_cast<float>((r * 7 + c * 3) % 11 - 5);
  return TextureRegressor(frame, features, weights, Eigen::VectorXf::LinSpaced(136, 0.5f, 1.0f), 42);
}

// The residual t - A0 of a texture given as a function of its frame pixel's position.
template <typename Texture>
Eigen::VectorXd residual_of(const TextureModel& frame, Texture texture) {
  Eigen::VectorXd t(frame.num_pixels());
  for (int k = 0; k < frame.num_pixels(); ++k) {
    const auto& p = frame.warp().pixels()[static_cast<std::size_t>(frame.mask_pixels()[static_cast<std::size_t>(k)])];
    t(k) = texture(p.x, p.y);
  }
  return t - frame.mean().cast<double>();
}

}  // namespace

TEST_CASE("texture regressor: the prediction is the linear map of the features plus the bias, per landmark") {
  const TextureModel frame = small_frame();
  for (const TextureFeatureOptions& features : {intensities_only(), TextureFeatureOptions{}}) {
    const TextureRegressor regressor = small_regressor(frame, features);
    REQUIRE(regressor.num_pixels() == frame.num_pixels());
    REQUIRE(regressor.num_points() == 68);
    const Eigen::VectorXd residual = Eigen::VectorXd::LinSpaced(regressor.num_pixels(), 2.0, -1.0);
    // A fit away from the reference shape, so that the shape features (by default) are not zero.
    Shape2D fitted = frame.warp().reference();
    fitted.col(1) += 0.05 * fitted.col(0);
    const Eigen::VectorXd x = regressor.features(residual, fitted);
    REQUIRE(x.size() == regressor.num_features());
    CHECK(x.head(residual.size()) == residual);
    const Shape2D d = regressor.predict(residual, fitted);
    REQUIRE(d.rows() == 68);
    for (int i : {0, 30, 67})
      for (int axis = 0; axis < 2; ++axis) {
        const int output = 2 * i + axis;
        double expected = regressor.weights()(regressor.num_features(), output);
        for (int f = 0; f < regressor.num_features(); ++f) expected += regressor.weights()(f, output) * x(f);
        CHECK(d(i, axis) == Approx(expected).margin(1e-5));
      }
    CHECK_THROWS_AS(regressor.predict(Eigen::VectorXd::Zero(4), fitted), Error);
  }
  CHECK(TextureRegressor::num_features(frame, intensities_only()) == frame.num_pixels());
}

TEST_CASE("texture features: the gradient histograms see an edge's direction, not its contrast or the mask") {
  const TextureModel frame = small_frame();
  TextureFeatureOptions features;
  features.histogram_weight = 1.0;
  features.shape_weight = 0.0;
  const cv::Size size = frame.warp().frame_size();
  const int cells_x = (size.width + features.cell_size - 1) / features.cell_size;
  const int cells_y = (size.height + features.cell_size - 1) / features.cell_size;
  const int bins = features.orientation_bins;
  REQUIRE(TextureRegressor::num_features(frame, features) == frame.num_pixels() + cells_x * cells_y * bins);
  const auto histograms = [&](const Eigen::VectorXd& residual) {
    return Eigen::VectorXd(TextureRegressor::compute_features(frame, features, residual, frame.warp().reference())
                               .tail(cells_x * cells_y * bins));
  };

  // A flat texture has no gradients at all; nor has a cell outside the mask (the frame's corner).
  const Eigen::VectorXd flat = histograms(residual_of(frame, [](int, int) { return 0.5; }));
  CHECK(flat.cwiseAbs().maxCoeff() == 0.0);

  // A texture that brightens downwards: every gradient points along +y, 90 degrees, the centre of
  // bin 4 of 9, so all the mass is in bin 4; and it is the same at ten times the contrast.
  const Eigen::VectorXd down = histograms(residual_of(frame, [](int, int y) { return 0.05 * y; }));
  const Eigen::VectorXd steep = histograms(residual_of(frame, [](int, int y) { return 0.5 * y; }));
  double in_bin_4 = 0.0, elsewhere = 0.0;
  for (Eigen::Index c = 0; c < cells_x * cells_y; ++c)
    for (int b = 0; b < bins; ++b) (b == 4 ? in_bin_4 : elsewhere) += std::abs(down(c * bins + b));
  CHECK(in_bin_4 > 1.0);
  CHECK(elsewhere == Approx(0.0).margin(1e-12));
  CHECK(steep.maxCoeff() > 0.0);
  // Normalised by the neighbourhood's energy: a tenfold contrast changes little (the floor).
  CHECK((steep - down).norm() < 0.2 * down.norm());
  CHECK(down(0) == 0.0);  // the top-left cell is outside the face mask
  CHECK(down(bins - 1) == 0.0);

  // A texture that brightens to the right: 0 degrees, halfway between bin 8's centre and bin 0's.
  const Eigen::VectorXd right = histograms(residual_of(frame, [](int x, int) { return 0.05 * x; }));
  double first = 0.0, last = 0.0, others = 0.0;
  for (Eigen::Index c = 0; c < cells_x * cells_y; ++c)
    for (int b = 0; b < bins; ++b) (b == 0 ? first : b == bins - 1 ? last : others) += right(c * bins + b);
  CHECK(first > 1.0);
  CHECK(last == Approx(first).epsilon(1e-9));
  CHECK(others == Approx(0.0).margin(1e-12));

  CHECK_THROWS_AS(
      TextureRegressor::compute_features(frame, features, Eigen::VectorXd::Zero(3), frame.warp().reference()), Error);
  TextureFeatureOptions bad = features;
  bad.cell_size = 1;
  CHECK_THROWS_AS(bad.validate(), Error);
  bad = features;
  bad.orientation_bins = 1;
  CHECK_THROWS_AS(bad.validate(), Error);
  bad = features;
  bad.histogram_weight = 0.0;
  CHECK_THROWS_AS(bad.validate(), Error);
  bad = features;
  bad.shape_weight = -1.0;
  CHECK_THROWS_AS(bad.validate(), Error);
}

TEST_CASE("texture features: the fitted shape is read in the frame's reference, whatever its pose") {
  const TextureModel frame = small_frame();
  TextureFeatureOptions features = intensities_only();
  features.shape_weight = 10.0;
  const Shape2D& reference = frame.warp().reference();
  REQUIRE(TextureRegressor::num_features(frame, features) == frame.num_pixels() + 2 * reference.rows());
  const Eigen::VectorXd residual = Eigen::VectorXd::Zero(frame.num_pixels());
  const auto shape_features = [&](const Shape2D& fitted) {
    return Eigen::VectorXd(TextureRegressor::compute_features(frame, features, residual, fitted).tail(136));
  };

  // The reference itself reads as zeros; a mouth opened by a tenth of the inter-ocular distance
  // reads as its lower lip's points moved down by weight x 0.1, wherever the face is in the image.
  CHECK(shape_features(reference).cwiseAbs().maxCoeff() == Approx(0.0).margin(1e-9));
  const double iod = ibug68::inter_ocular_distance(reference);
  Shape2D opened = reference;
  for (int i : {56, 57, 58, 65, 66, 67}) opened(i, 1) += 0.1 * iod;
  const SimilarityTransform pose = SimilarityTransform::from_scale_rotation(3.0, 0.4, 120.0, -35.0);
  const Eigen::VectorXd direct = shape_features(opened);
  const Eigen::VectorXd posed = shape_features(pose.apply(opened));
  CHECK((posed - direct).cwiseAbs().maxCoeff() < 1e-9);
  // The similarity that aligns the opened mouth to the reference also moves the other points a
  // little, so the lower lip's y stands out: about 1 against about 0.
  CHECK(direct(2 * 57 + 1) > 0.8);
  CHECK(std::abs(direct(2 * 30 + 1)) < 0.2);
  CHECK_THROWS_AS(TextureRegressor::compute_features(frame, features, residual, reference.topRows(10)), Error);
  // Without shape features, the shape is not read (so any shape, even none, gives the same).
  CHECK(TextureRegressor::compute_features(frame, intensities_only(), residual, Shape2D()).size() ==
        frame.num_pixels());
}

TEST_CASE("texture regressor: round trip through a model file, and bad data refused") {
  const TextureModel frame = small_frame();
  TextureFeatureOptions features;
  features.cell_size = 3;
  features.orientation_bins = 6;
  features.histogram_weight = 2.5;
  features.shape_weight = 7.5;
  const TextureRegressor regressor = small_regressor(frame, features);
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
  CHECK(back.feature_options().gradient_histograms);
  CHECK(back.feature_options().cell_size == 3);
  CHECK(back.feature_options().orientation_bins == 6);
  CHECK(back.feature_options().histogram_weight == 2.5);
  CHECK(back.feature_options().shape_weight == 7.5);

  // Sizes and numbers the constructor refuses.
  const Eigen::Index rows = TextureRegressor::num_features(frame, features) + 1;
  const Eigen::VectorXf ones = Eigen::VectorXf::Ones(136);
  CHECK_THROWS_AS(TextureRegressor(frame, features, Eigen::MatrixXf::Zero(rows - 1, 136), ones),
                  Error);  // not the frame's
  CHECK_THROWS_AS(TextureRegressor(frame, features, Eigen::MatrixXf::Zero(rows, 134), Eigen::VectorXf::Ones(134)),
                  Error);
  CHECK_THROWS_AS(TextureRegressor(frame, features, Eigen::MatrixXf::Zero(rows, 136), Eigen::VectorXf::Ones(4)), Error);
  CHECK_THROWS_AS(TextureRegressor(frame, features, Eigen::MatrixXf::Zero(rows, 136), Eigen::VectorXf::Zero(136)),
                  Error);
  CHECK_THROWS_AS(TextureRegressor(TextureModel(), features, Eigen::MatrixXf::Zero(rows, 136), ones), Error);
  Eigen::MatrixXf not_finite = Eigen::MatrixXf::Zero(rows, 136);
  not_finite(2, 3) = std::numeric_limits<float>::infinity();
  CHECK_THROWS_AS(TextureRegressor(frame, features, not_finite, ones), Error);
  CHECK(TextureRegressor().empty());

  CHECK_THROWS_AS(TextureRegressor(frame, intensities_only(), Eigen::MatrixXf::Zero(rows, 136), ones), Error);

  // A file with the frame (or without) and a TXRG of the given sizes and cell size.
  const auto file_with = [&](bool with_frame, Eigen::Index weight_rows, Eigen::Index variances, int cell_size = 3) {
    ModelFile f;
    if (with_frame) frame.write(f, TextureRegressor::kTextureFrameTag);
    ByteWriter payload;
    payload.i32(1);
    payload.i32(1);
    payload.i32(cell_size);
    payload.i32(features.orientation_bins);
    payload.f64(features.histogram_weight);
    payload.f64(features.shape_weight);
    payload.matrix_f32(Eigen::MatrixXf::Zero(weight_rows, 136));
    payload.matrix_f32(Eigen::MatrixXf::Ones(variances, 1));
    f.add(TextureRegressor::kSectionTag, TextureRegressor::kSectionVersion, payload);
    return f;
  };
  CHECK_NOTHROW(TextureRegressor::read(file_with(true, rows, 136)));
  CHECK_THROWS_AS(TextureRegressor::read(file_with(false, rows, 136)), Error);
  CHECK_THROWS_WITH(TextureRegressor::read(file_with(true, rows, 4)), Catch::Contains("residual variances"));
  CHECK_THROWS_WITH(TextureRegressor::read(file_with(true, rows + 3, 136)), Catch::Contains("TXRF"));
  CHECK_THROWS_WITH(TextureRegressor::read(file_with(true, rows, 136, 0)), Catch::Contains("cell_size"));
  // Version 1, from before the features were stored, read the intensities only.
  ModelFile version_1;
  frame.write(version_1, TextureRegressor::kTextureFrameTag);
  ByteWriter old_payload;
  old_payload.i32(7);
  old_payload.matrix_f32(Eigen::MatrixXf::Zero(frame.num_pixels() + 1, 136));
  old_payload.matrix_f32(Eigen::MatrixXf::Ones(136, 1));
  version_1.add(TextureRegressor::kSectionTag, 1, old_payload);
  const TextureRegressor old = TextureRegressor::read(version_1);
  CHECK_FALSE(old.feature_options().gradient_histograms);
  CHECK(old.num_features() == frame.num_pixels());
  CHECK(old.training_fits() == 7);
  // Version 2, from before the shape features, read without them.
  ModelFile version_2;
  frame.write(version_2, TextureRegressor::kTextureFrameTag);
  ByteWriter payload_2;
  payload_2.i32(9);
  payload_2.i32(0);
  payload_2.i32(4);
  payload_2.i32(9);
  payload_2.f64(3.0);
  payload_2.matrix_f32(Eigen::MatrixXf::Zero(frame.num_pixels() + 1, 136));
  payload_2.matrix_f32(Eigen::MatrixXf::Ones(136, 1));
  version_2.add(TextureRegressor::kSectionTag, 2, payload_2);
  const TextureRegressor v2 = TextureRegressor::read(version_2);
  CHECK(v2.feature_options().shape_weight == 0.0);
  CHECK(v2.num_features() == frame.num_pixels());
  CHECK(v2.training_fits() == 9);
  // A newer section version.
  ModelFile newer;
  frame.write(newer, TextureRegressor::kTextureFrameTag);
  ByteWriter short_payload;
  short_payload.i32(1);
  newer.add(TextureRegressor::kSectionTag, TextureRegressor::kSectionVersion + 1, short_payload);
  CHECK_THROWS_WITH(TextureRegressor::read(newer), Catch::Contains("newer"));
  // A truncated section.
  ModelFile truncated;
  frame.write(truncated, TextureRegressor::kTextureFrameTag);
  truncated.add(TextureRegressor::kSectionTag, TextureRegressor::kSectionVersion, short_payload);
  CHECK_THROWS_AS(TextureRegressor::read(truncated), Error);
}
