#include <catch2/catch.hpp>

#include "facetrack/core/error.hpp"
#include "facetrack/fit/fitter.hpp"
#include "facetrack/models/shape_model_training.hpp"
#include "facetrack/patches/patch_expert_training.hpp"
#include "fit_fixtures.hpp"
#include "model_fixtures.hpp"
#include "response_targets.hpp"
#include "synthetic_faces.hpp"

using namespace facetrack;
using namespace facetrack::testing;

namespace {

ResponseMap gaussian_blob_map(int window, double cx, double cy, double sigma) {
  ResponseMap map;
  map.probability = cv::Mat(window, window, CV_32F);
  for (int r = 0; r < window; ++r)
    for (int c = 0; c < window; ++c)
      map.probability.at<float>(r, c) =
          static_cast<float>(std::exp(-((c - cx) * (c - cx) + (r - cy) * (r - cy)) / (2 * sigma * sigma)));
  map.origin = Eigen::Vector2d(100, 200);
  return map;
}

}  // namespace

TEST_CASE("the Gaussian target of a response map is its peak, to sub-pixel") {
  const ResponseMap map = gaussian_blob_map(11, 4.3, 6.0, 1.0);
  const auto g = detail::gaussian_target(map, true);
  CHECK(g.mean.x() == Approx(104.3).margin(0.1));
  CHECK(g.mean.y() == Approx(206.0).margin(0.05));
  CHECK(g.covariance(0, 0) == Approx(1.0).margin(0.15));
  CHECK(g.covariance(0, 1) == Approx(0.0).margin(0.05));
  const auto coarse = detail::gaussian_target(map, false);
  CHECK(coarse.mean.x() == 104.0);
}

TEST_CASE("the mean-shift target moves towards the density") {
  const ResponseMap map = gaussian_blob_map(11, 5.0, 5.0, 1.0);
  const Eigen::Vector2d from(103.0, 205.0);
  const Eigen::Vector2d to = detail::mean_shift_target(map, from, 1.5);
  CHECK(to.x() > 103.0);
  CHECK(to.x() < 105.0 + 1e-9);
  CHECK(to.y() == Approx(205.0).margin(1e-6));
}

TEST_CASE("fitting a synthetic face from a perturbed start recovers the truth") {
  const auto& s = synthetic_setup();
  const auto faces = synthetic_blob_faces(s.model, 5, 33);
  for (auto approximation : {ResponseApproximation::Gaussian, ResponseApproximation::KdeMeanShift}) {
    FitOptions options;
    options.method = FitMethod::Clm;
    options.windows = {15, 9};
    options.approximation = approximation;
    const Fitter fitter(s.model, s.experts, options);
    for (const auto& face : faces) {
      const ShapeParameters truth = s.model.project(face.shape);
      ShapeParameters start{Eigen::VectorXd::Zero(s.model.num_modes()), truth.pose};
      start.pose.tx += 5.0;
      start.pose.ty -= 4.0;
      start.pose = SimilarityTransform::from_scale_rotation(truth.pose.scale() * 1.07, truth.pose.rotation() + 0.08,
                                                            start.pose.tx, start.pose.ty);
      const double before = mean_point_error(s.model.instance(start.params, start.pose), face.shape);
      const FitResult result = fitter.fit(face.image, start);
      const double after = mean_point_error(result.shape, face.shape);
      INFO("approximation " << static_cast<int>(approximation) << ": " << before << " px -> " << after << " px, "
                            << result.reason);
      CHECK(before > 4.0);
      CHECK(after < 1.0);
      CHECK(result.confidence > 0.0);
      CHECK(result.confidence <= 1.0);
      CHECK(result.iterations > 0);
      CHECK_FALSE(result.reason.empty());
    }
  }
}

TEST_CASE("a fit that moves the largest shape modes leaves the others where the start put them") {
  const auto& s = synthetic_setup();
  REQUIRE(s.model.num_modes() >= 3);
  const auto faces = synthetic_blob_faces(s.model, 3, 35);
  FitOptions all;
  all.method = FitMethod::Clm;
  all.windows = {15, 9};
  FitOptions largest = all;
  largest.shape_modes = 2;
  const Fitter fit_all(s.model, s.experts, all), fit_largest(s.model, s.experts, largest);
  for (const auto& face : faces) {
    const ShapeParameters truth = s.model.project(face.shape);
    ShapeParameters start{Eigen::VectorXd::Zero(s.model.num_modes()), truth.pose};
    // The smaller modes start at the truth, the two largest at the mean; the pose is moved.
    start.params.tail(s.model.num_modes() - 2) = truth.params.tail(s.model.num_modes() - 2);
    start.pose.tx += 3.0;
    start.pose.ty -= 2.0;
    const FitResult moved_largest = fit_largest.fit(face.image, start);
    const FitResult moved_all = fit_all.fit(face.image, start);
    INFO("start " << mean_point_error(s.model.instance(start.params, start.pose), face.shape) << " px; two modes "
                  << mean_point_error(moved_largest.shape, face.shape) << " px, all "
                  << mean_point_error(moved_all.shape, face.shape) << " px");
    CHECK(moved_largest.params.params.tail(s.model.num_modes() - 2) == start.params.tail(s.model.num_modes() - 2));
    CHECK((moved_largest.params.params.head(2) - start.params.head(2)).norm() > 0.0);
    CHECK(mean_point_error(moved_largest.shape, face.shape) < 1.0);
    CHECK((moved_all.params.params.tail(s.model.num_modes() - 2) - start.params.tail(s.model.num_modes() - 2))
              .norm() > 0.0);
  }
  // More modes than the model has means all of them.
  FitOptions more = all;
  more.shape_modes = 1000;
  const ShapeParameters truth = s.model.project(faces.front().shape);
  CHECK(Fitter(s.model, s.experts, more).fit(faces.front().image, truth).shape.isApprox(
      fit_all.fit(faces.front().image, truth).shape));
}

TEST_CASE("fit options are validated") {
  FitOptions options;
  options.shape_modes = -1;
  CHECK_THROWS_AS(options.validate(), Error);
  options = {};
  options.windows = {8};
  CHECK_THROWS_AS(options.validate(), Error);
  options = {};
  options.iterations = 0;
  CHECK_THROWS_AS(options.validate(), Error);
  options.iterations = 2000000000;  // would look like a hang
  CHECK_THROWS_AS(options.validate(), Error);
  const auto& s = synthetic_setup();
  FitOptions clm;
  clm.method = FitMethod::Clm;
  CHECK_THROWS_AS(Fitter(s.model, PatchExperts(), clm), Error);
  const Fitter fitter(s.model, s.experts, clm);
  CHECK_THROWS_AS(fitter.fit(cv::Mat(), {}), Error);
  // The default is the tools' clm+aam, which needs a texture model.
  CHECK(FitOptions{}.method == FitMethod::ClmAam);
  CHECK_THROWS_WITH(Fitter(s.model, s.experts, FitOptions{}), Catch::Contains("texture"));
}

TEST_CASE("the fit options' words are defined once and parse back") {
  CHECK(std::string(to_string(FitMethod::ClmAam)) == "clm+aam");
  CHECK(parse_enum<FitMethod>("clm") == FitMethod::Clm);
  CHECK(parse_enum<ResponseApproximation>("kde") == ResponseApproximation::KdeMeanShift);
  CHECK(parse_enum<TextureScaling>("cost") == TextureScaling::CostRatio);
  CHECK(parse_enum<TextureDescent>("project-out") == TextureDescent::ProjectOut);
  CHECK(enum_word_list<TextureDescent>(",") == "auto,learned,project-out");
  for (const std::string& word : enum_words<FitStatus>()) CHECK(to_string(parse_enum<FitStatus>(word)) == word);
  CHECK_THROWS_WITH(parse_enum<FitMethod>("aam"), "'aam' is not a fit method (one of: clm, clm+aam)");
  CHECK_FALSE(find_enum<ResponseApproximation>("Gaussian"));  // exactly as written
}

TEST_CASE("the confidence is the patch experts' probability at the returned landmarks") {
  const auto& s = synthetic_setup();
  const auto faces = synthetic_blob_faces(s.model, 3, 41);
  // One level, so that its frame is the start pose's: the fit warps the image into the level's
  // frame once, at the pose the level starts from.
  FitOptions options;
  options.method = FitMethod::Clm;
  options.windows = {9};
  const Fitter fitter(s.model, s.experts, options);
  for (const auto& face : faces) {
    const ShapeParameters truth = s.model.project(face.shape);
    ShapeParameters start{Eigen::VectorXd::Zero(s.model.num_modes()), truth.pose};
    start.pose.tx += 2.0;
    const FitResult result = fitter.fit(face.image, start);
    REQUIRE(result.status != FitStatus::Diverged);
    // Measured independently: a one-pixel response map at each returned landmark.
    const int finest = s.experts.num_scales() - 1;
    const ReferenceFrame& frame = s.experts.scale(finest).frame;
    const SimilarityTransform to_frame = frame.image_to_frame(start.pose);
    const std::vector<cv::Mat> channels = patch_channels(frame.warp(face.image, to_frame), s.experts.num_channels());
    const Shape2D landmarks = to_frame.apply(result.shape);
    double total = 0.0;
    for (Eigen::Index i = 0; i < landmarks.rows(); ++i) {
      const Eigen::Vector2d x = landmarks.row(i).transpose();
      total += s.experts.response(channels, finest, static_cast<int>(i), x, 1, 1.0).probability.at<float>(0, 0);
    }
    CHECK(result.confidence == Approx(total / static_cast<double>(landmarks.rows())).epsilon(1e-5));
    CHECK(result.confidence > 0.0);
  }
}

TEST_CASE("a degenerate step is its own status, not 'all iterations used'") {
  const auto& s = synthetic_setup();
  // A shape model with a mode of no variance: its prior term is infinite, so the full
  // Gauss-Newton steps have no finite solution.
  Eigen::VectorXd eigenvalues = s.model.eigenvalues();
  eigenvalues(0) = 0.0;
  const ShapeModel degenerate(s.model.mean(), s.model.basis(), eigenvalues);
  FitOptions options;
  options.method = FitMethod::Clm;
  const Fitter fitter(degenerate, s.experts, options);
  const auto faces = synthetic_blob_faces(s.model, 1, 7);
  const ShapeParameters start = s.model.project(faces.front().shape);
  const FitResult result = fitter.fit(faces.front().image, start);
  INFO(result.reason);
  CHECK(result.status == FitStatus::NonFiniteStep);
  CHECK(std::string(to_string(result.status)) == "non_finite_step");
  CHECK_THAT(result.reason, Catch::Contains("not finite"));
  CHECK(result.shape.allFinite());
  CHECK(result.confidence > 0.0);
  CHECK(result.confidence <= 1.0);
}

TEST_CASE("a start pose of no scale or not finite is a failed fit, not a crash") {
  const auto& s = synthetic_setup();
  const auto faces = synthetic_blob_faces(s.model, 1, 5);
  FitOptions clm;
  clm.method = FitMethod::Clm;
  const Fitter fitter(s.model, s.experts, clm);
  const ShapeParameters truth = s.model.project(faces.front().shape);
  for (const SimilarityTransform pose :
       {SimilarityTransform{1e-311, 0.0, 50.0, 50.0}, SimilarityTransform{0.0, 0.0, 50.0, 50.0},
        SimilarityTransform{truth.pose.a, truth.pose.b, std::nan(""), 0.0},
        SimilarityTransform{-5e306, 1.0, 0.0, 0.0}}) {
    const FitResult result = fitter.fit(faces.front().image, {truth.params, pose});
    INFO(result.reason);
    CHECK(result.status == FitStatus::BadStart);
    CHECK(result.confidence == 0.0);
    CHECK(std::string(to_string(result.status)) == "bad_start");
  }
}
