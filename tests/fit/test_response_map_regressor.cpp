#include <catch2/catch.hpp>
#include <limits>
#include <random>

#include "facetrack/core/byte_io.hpp"
#include "facetrack/core/error.hpp"
#include "facetrack/core/model_file.hpp"
#include "facetrack/fit/response_map_regressor_training.hpp"
#include "fit_fixtures.hpp"
#include "test_data.hpp"

using namespace facetrack;
using namespace facetrack::testing;

namespace {

// Rows of random features whose offsets are a known affine map of them: the regression must
// find the map.
std::vector<ResponseMapTrainingRow> linear_rows(const Eigen::MatrixXf& map, const Eigen::VectorXf& bias, int n,
                                                unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> gauss(0.0f, 1.0f);
  std::vector<ResponseMapTrainingRow> rows(static_cast<std::size_t>(n));
  for (auto& row : rows) {
    row.features.values = Eigen::VectorXf::NullaryExpr(map.cols(), [&] { return gauss(rng); });
    row.offsets = map * row.features.values + bias;
    row.fit_error = 0.01;
  }
  return rows;
}

// `shape` with every landmark moved by `shift` (image pixels).
Shape2D shifted(const Shape2D& shape, const Eigen::RowVector2d& shift) { return shape.rowwise() + shift; }

}  // namespace

TEST_CASE("the response maps' regression recovers a known affine map and leaves out fits of the wrong face") {
  // 9 landmarks with 1 x 1 "maps": 9 features, 18 offsets.
  const int points = 9, window = 1;
  std::mt19937 rng(5);
  std::normal_distribution<float> gauss(0.0f, 1.0f);
  const Eigen::MatrixXf map = Eigen::MatrixXf::NullaryExpr(2 * points, points, [&] { return gauss(rng); });
  const Eigen::VectorXf bias = Eigen::VectorXf::NullaryExpr(2 * points, [&] { return gauss(rng); });
  std::vector<ResponseMapTrainingRow> rows = linear_rows(map, bias, 400, 6);
  // Two rows of a wrong face: huge offsets that would pull a least-squares solution away.
  for (int k = 0; k < 2; ++k) {
    ResponseMapTrainingRow wrong = rows[static_cast<std::size_t>(k)];
    wrong.offsets.array() += 500.0f;
    wrong.fit_error = 0.5;
    rows.push_back(wrong);
  }
  ResponseMapRegressorTrainingOptions options;
  options.window = window;
  options.ridge = 1e-6;
  ResponseMapRegressorSummary summary;
  const ResponseMapRegressor regressor = train_response_map_regressor(rows, 1, options, &summary);
  CHECK(summary.training_fits == 400);
  CHECK(summary.left_out == 2);
  CHECK(summary.nme_after < 1e-3 * summary.nme_before);
  REQUIRE(regressor.num_points() == points);
  CHECK(regressor.scale() == 1);
  CHECK(regressor.window() == window);
  CHECK(regressor.training_fits() == 400);
  for (const ResponseMapTrainingRow& row : linear_rows(map, bias, 5, 7))
    CHECK((regressor.offsets(row.features) - row.offsets).cwiseAbs().maxCoeff() < 1e-3f);

  // A stronger ridge shrinks the map towards the mean offset.
  options.ridge = 1e3;
  const ResponseMapRegressor shrunk = train_response_map_regressor(rows, 1, options);
  const ResponseMapTrainingRow probe = linear_rows(map, bias, 1, 8).front();
  CHECK((shrunk.offsets(probe.features) - bias).norm() < (regressor.offsets(probe.features) - bias).norm());

  options.max_fit_error = 0.001;
  CHECK_THROWS_WITH(train_response_map_regressor(rows, 1, options), Catch::Contains("no training fit"));
}

TEST_CASE("the response maps' regressor moves shifted fits of synthetic faces back to the truth") {
  const SyntheticSetup& s = synthetic_setup();
  const int scale = 1, window = 7;
  // Fits off by a shift of the kind a fitter leaves (1.5 px right, 1 px down, each face its own
  // jitter about it), and the same faces well fitted: the regressor must tell them apart from the
  // maps alone.
  std::mt19937 rng(9);
  std::normal_distribution<double> jitter(0.0, 0.3);
  std::vector<ResponseMapTrainingRow> rows;
  for (const LabelledImage& face : synthetic_blob_faces(s.model, 60, 43)) {
    for (const Eigen::RowVector2d shift : {Eigen::RowVector2d(1.5, 1.0), Eigen::RowVector2d(0.0, 0.0)}) {
      const Shape2D fit = shifted(face.shape, shift + Eigen::RowVector2d(jitter(rng), jitter(rng)));
      rows.push_back(response_map_training_row(face.image, fit, face.shape, s.experts, s.model, scale, window));
    }
  }
  ResponseMapRegressorTrainingOptions options;
  options.window = window;
  const ResponseMapRegressor regressor = train_response_map_regressor(rows, scale, options);
  REQUIRE(regressor.num_points() == 68);
  for (const LabelledImage& face : synthetic_blob_faces(s.model, 4, 44)) {
    const Shape2D off = shifted(face.shape, Eigen::RowVector2d(1.5, 1.0));
    const Shape2D corrected = regressor.correct(face.image, off, s.experts, s.model);
    const double before = mean_point_error(off, face.shape), after = mean_point_error(corrected, face.shape);
    INFO(before << " px -> " << after << " px");
    CHECK(after < 0.5 * before);
    // A good fit is left about where it is.
    CHECK(mean_point_error(regressor.correct(face.image, face.shape, s.experts, s.model), face.shape) < 0.6);
  }
}

TEST_CASE("a response maps' regressor round-trips through a model file; a bad section is refused") {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  const int points = 68, window = 3;
  const Eigen::MatrixXf weights = Eigen::MatrixXf::NullaryExpr(
      ResponseMapRegressor::num_features(points, window) + 1, 2 * points, [&] { return u(rng); });
  const ResponseMapRegressor regressor(2, window, weights, 123);
  TempDir dir;
  ModelFile file;
  regressor.write(file);
  file.save(dir / "rm.ftm");
  const ResponseMapRegressor back = ResponseMapRegressor::read(ModelFile::load(dir / "rm.ftm"));
  CHECK(back.scale() == 2);
  CHECK(back.window() == window);
  CHECK(back.training_fits() == 123);
  CHECK(back.weights() == weights);

  CHECK_THROWS_WITH(ResponseMapRegressor::read(ModelFile()), Catch::Contains("no RMRG section"));
  const auto section = [&](std::uint32_t version, int scale, int win, const Eigen::MatrixXf& w) {
    ByteWriter out;
    out.i32(scale);
    out.i32(win);
    out.i32(1);
    out.matrix_f32(w);
    ModelFile f;
    f.add(ResponseMapRegressor::kSectionTag, version, out);
    return f;
  };
  CHECK_THROWS_WITH(ResponseMapRegressor::read(section(2, 2, window, weights)), Catch::Contains("newer facetrack"));
  CHECK_THROWS_WITH(ResponseMapRegressor::read(section(1, 2, 4, weights)), Catch::Contains("bad window"));
  CHECK_THROWS_WITH(ResponseMapRegressor::read(section(1, -1, window, weights)), Catch::Contains("bad patch scale"));
  CHECK_THROWS_WITH(ResponseMapRegressor::read(section(1, 2, 5, weights)),
                    Catch::Contains("do not match the landmarks and the window"));
  Eigen::MatrixXf not_finite = weights;
  not_finite(3, 4) = std::numeric_limits<float>::quiet_NaN();
  CHECK_THROWS_WITH(ResponseMapRegressor::read(section(1, 2, window, not_finite)), Catch::Contains("non-finite"));
}

TEST_CASE("response map regressor training options are validated") {
  ResponseMapRegressorTrainingOptions options;
  CHECK_NOTHROW(options.validate());
  options.window = 4;
  CHECK_THROWS_WITH(options.validate(), Catch::Contains("window"));
  options = {};
  options.ridge = 0.0;
  CHECK_THROWS_WITH(options.validate(), Catch::Contains("ridge"));
  options = {};
  options.max_fit_error = -1.0;
  CHECK_THROWS_WITH(options.validate(), Catch::Contains("max_fit_error"));
  options = {};
  options.scale = -2;
  CHECK_THROWS_WITH(options.validate(), Catch::Contains("scale"));
}
