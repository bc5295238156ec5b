// The AAM texture term (src/fit/texture_term.*) and the CLM + AAM fitter (FitMethod::ClmAam).

#include <Eigen/Eigenvalues>
#include <catch2/catch.hpp>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "facetrack/core/error.hpp"
#include "facetrack/fit/fine_texture_step.hpp"
#include "facetrack/fit/fitter.hpp"
#include "facetrack/fit/texture_regressor_training.hpp"
#include "facetrack/models/shape_model_training.hpp"
#include "facetrack/models/texture_model_training.hpp"
#include "facetrack/patches/patch_expert_training.hpp"
#include "model_fixtures.hpp"
#include "synthetic_faces.hpp"
#include "texture_term.hpp"

using namespace facetrack;
using namespace facetrack::testing;

namespace {

struct TexturedSetup {
  ShapeModel model;
  PatchExperts experts;
  TextureModel texture;
  std::vector<LabelledImage> faces;  // held-out blob faces with known shapes
};

// Shape model, patch experts and a texture model, all trained on synthetic blob faces.
const TexturedSetup& setup() {
  static const TexturedSetup s = [] {
    TexturedSetup out;
    out.model = synthetic_shape_model(200, 31);
    const auto training = synthetic_blob_faces(out.model, 40, 32);
    PatchTrainingOptions options;
    options.scales = {25.0, 40.0};
    out.experts = train_patch_experts(training, out.model, options);
    out.texture = train_texture_model(training, out.model);
    out.faces = synthetic_blob_faces(out.model, 4, 33);
    return out;
  }();
  return s;
}

double points_error(const Shape2D& a, const Shape2D& b, int from, int to) {
  return (a.middleRows(from, to - from) - b.middleRows(from, to - from)).rowwise().norm().mean();
}

// A start away from the truth: shifted, scaled and rotated, with the mean shape.
ShapeParameters perturbed(const ShapeModel& model, const Shape2D& truth_shape, double shift, double scale,
                          double angle) {
  const ShapeParameters truth = model.project(truth_shape);
  return {Eigen::VectorXd::Zero(model.num_modes()),
          SimilarityTransform::from_scale_rotation(truth.pose.scale() * scale, truth.pose.rotation() + angle,
                                                   truth.pose.tx + shift, truth.pose.ty - 0.8 * shift)};
}

// A smooth random float image, so that the bilinear samples' derivative and the image gradient
// agree closely (the bilinear slope is a one-sided difference: its disagreement with the
// central-difference gradient falls as 1 / smoothness, about 10% at sigma 4 and 2% at sigma 8).
cv::Mat smooth_image(cv::Size size, unsigned seed) {
  cv::Mat image(size, CV_32F);
  cv::theRNG().state = seed;
  cv::randu(image, 0.0, 255.0);
  cv::GaussianBlur(image, image, cv::Size(0, 0), 8.0);
  return image;
}

}  // namespace

TEST_CASE("the texture term's steepest-descent images match numeric differences") {
  const auto& s = setup();
  const detail::TextureTerm term(s.texture);
  REQUIRE(term.num_pixels() > 100);
  const detail::TextureImage image = detail::make_texture_image(smooth_image(cv::Size(240, 240), 7));
  const Shape2D shape = s.faces[0].shape;
  // Theta = the landmark coordinates themselves, so the Jacobian is the identity.
  const Eigen::Index unknowns = 2 * shape.rows();
  const Eigen::MatrixXd identity = Eigen::MatrixXd::Identity(unknowns, unknowns);
  const Eigen::MatrixXd analytic = term.steepest_descent(image, shape, identity, unknowns);

  const double h = 0.25;  // a central difference over half a pixel, like the gradient's
  Eigen::MatrixXd numeric(analytic.rows(), analytic.cols());
  for (Eigen::Index k = 0; k < unknowns; ++k) {
    Shape2D plus = shape, minus = shape;
    plus(k / 2, k % 2) += h;
    minus(k / 2, k % 2) -= h;
    numeric.col(k) = (term.sample(image, plus) - term.sample(image, minus)) / (2 * h);
  }
  const double relative = (analytic - numeric).norm() / numeric.norm();
  INFO("relative difference " << relative);
  CHECK(numeric.norm() > 0.0);
  CHECK(relative < 0.05);
  // The normalised texture has zero mean and fixed norm: every steepest-descent image keeps it
  // so (to first order), which is what linearising through the normalisation buys.
  const Eigen::VectorXd t = term.sample(image, shape);
  CHECK(analytic.colwise().sum().cwiseAbs().maxCoeff() < 1e-9 * analytic.norm());
  CHECK((t.transpose() * analytic).cwiseAbs().maxCoeff() < 1e-9 * analytic.norm() * t.norm());
}

TEST_CASE("the texture term's gradient is the derivative of its cost") {
  const auto& s = setup();
  const detail::TextureTerm term(s.texture);
  const detail::TextureImage image = detail::make_texture_image(s.faces[1].image);
  // Slightly off the truth, so that the cost is not at its minimum.
  Shape2D shape = s.faces[1].shape;
  shape.col(0).array() += 1.5;
  const Eigen::Index unknowns = 2 * shape.rows();
  const Eigen::MatrixXd identity = Eigen::MatrixXd::Identity(unknowns, unknowns);
  const detail::TextureLinearisation lin = term.linearise(image, shape, identity, unknowns);
  REQUIRE(lin.valid);
  CHECK(lin.cost == Approx(term.cost(image, shape)).epsilon(1e-9));
  // The Gauss-Newton Hessian is symmetric and positive semi-definite.
  CHECK((lin.hessian - lin.hessian.transpose()).norm() < 1e-9 * lin.hessian.norm());
  CHECK(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(lin.hessian).eigenvalues().minCoeff() >
        -1e-6 * lin.hessian.norm());

  // The step -H^-1 g (regularised: the jaw landmarks are not seen) lowers the cost.
  const Eigen::MatrixXd regularised =
      lin.hessian + 1e-3 * lin.hessian.trace() / unknowns * Eigen::MatrixXd::Identity(unknowns, unknowns);
  const Eigen::VectorXd step = -regularised.ldlt().solve(lin.gradient);
  Shape2D moved = shape + as_shape(step);
  CHECK(term.cost(image, moved) < lin.cost);

  // The gradient against a numeric derivative of the cost, along that direction.
  const double h = 1e-3;
  const Eigen::VectorXd direction = step.normalized();
  const double numeric =
      (term.cost(image, shape + as_shape(h * direction)) - term.cost(image, shape - as_shape(h * direction))) / (2 * h);
  const double analytic = lin.gradient.dot(direction);
  INFO("directional derivative: analytic " << analytic << ", numeric " << numeric);
  CHECK(analytic < 0.0);
  CHECK(analytic == Approx(numeric).epsilon(0.15));
}

TEST_CASE("the texture term's Hessian is SD^T (I - A A^T) SD, whatever the Jacobian, and its full trace") {
  // linearise() forms SD A through the Jacobian's factor and the normalisation's rank-one terms
  // (the fast way); here the same Hessian and gradient from the explicit SD and A.
  const auto& s = setup();
  const detail::TextureTerm term(s.texture);
  const detail::TextureImage image = detail::make_texture_image(s.faces[2].image);
  Shape2D shape = s.faces[2].shape;
  shape.col(1).array() -= 1.0;
  const Eigen::Index points = shape.rows();
  cv::theRNG().state = 5;
  cv::Mat random_jacobian(static_cast<int>(2 * points), 9, CV_64F);
  cv::randn(random_jacobian, 0.0, 1.0);
  Eigen::MatrixXd jacobian(2 * points, 9);
  for (Eigen::Index r = 0; r < jacobian.rows(); ++r)
    for (Eigen::Index c = 0; c < jacobian.cols(); ++c)
      jacobian(r, c) = random_jacobian.at<double>(static_cast<int>(r), static_cast<int>(c));
  for (const Eigen::Index unknowns : {Eigen::Index{4}, Eigen::Index{9}}) {
    const detail::TextureLinearisation lin = term.linearise(image, shape, jacobian, unknowns);
    REQUIRE(lin.valid);
    const Eigen::MatrixXd sd = term.steepest_descent(image, shape, jacobian, unknowns);  // N x U
    const Eigen::MatrixXd a = s.texture.basis().cast<double>();
    const Eigen::MatrixXd sd_in_basis = sd.transpose() * a;
    const Eigen::MatrixXd expected = sd.transpose() * sd - sd_in_basis * sd_in_basis.transpose();
    Eigen::VectorXd r = term.residual(image, shape);
    r -= a * (a.transpose() * r);
    const Eigen::VectorXd expected_gradient = sd.transpose() * r;
    const Eigen::MatrixXd sd_all = term.steepest_descent(image, shape, jacobian, jacobian.cols());
    const Eigen::MatrixXd sd_all_in_basis = sd_all.transpose() * a;
    const double expected_full_trace =
        (sd_all.transpose() * sd_all - sd_all_in_basis * sd_all_in_basis.transpose()).trace();
    INFO("unknowns " << unknowns);
    CHECK(lin.hessian.rows() == unknowns);
    CHECK(lin.full_trace == Approx(expected_full_trace).epsilon(1e-9));
    CHECK((lin.hessian - expected).norm() < 1e-9 * expected.norm());
    CHECK((lin.hessian - lin.hessian.transpose()).norm() == 0.0);
    CHECK((lin.gradient - expected_gradient).norm() < 1e-9 * expected_gradient.norm());
  }
}

namespace {

// `texture` painted into the face's image at its true shape, on a flat background.
cv::Mat painted_face(const TextureModel& model, const Eigen::VectorXf& texture, const LabelledImage& face) {
  const cv::Mat painted = model.warp().warp_back(model.to_frame_image(texture), face.shape, face.image.size());
  cv::Mat image;
  painted.convertTo(image, CV_8U, 40.0, 128.0);
  cv::GaussianBlur(image, image, cv::Size(3, 3), 0.7);
  return image;
}

// A fit by the texture term and the shape prior alone (w = 1), from a start already close.
FitOptions texture_only_options() {
  FitOptions options;
  options.windows = {9};
  options.method = FitMethod::ClmAam;
  options.texture_descent = TextureDescent::ProjectOut;
  options.texture_weight = 1.0;
  options.rigid_iterations = 5;
  options.iterations = 10;
  return options;
}

}  // namespace

TEST_CASE("the texture term alone refines a face rendered from the texture model") {
  const auto& s = setup();
  const LabelledImage& face = s.faces[2];
  // The model's mean texture painted into the image at the true shape, on a flat background:
  // the texture term is the only information there is about where the face is.
  const cv::Mat image = painted_face(s.texture, s.texture.mean(), face);
  const FitOptions options = texture_only_options();
  const Fitter fitter(s.model, s.experts, &s.texture, options);
  const ShapeModel& model = s.model;
  // The texture refines a fit that is already close (the paper starts it from the CLM's
  // result): the start is halfway to the truth's shape parameters, shifted, scaled and rotated.
  ShapeParameters start = perturbed(model, face.shape, 2.0, 1.03, 0.03);
  start.params = 0.5 * model.project(face.shape).params;
  const Shape2D start_shape = model.instance(start.params, start.pose);
  const FitResult result = fitter.fit(image, start);
  // Eyes and lips are what the texture sees.
  const double before = points_error(start_shape, face.shape, 36, 68);
  const double after = points_error(result.shape, face.shape, 36, 68);
  INFO(before << " px -> " << after << " px; texture cost " << result.texture_cost << ", K " << result.texture_scale);
  CHECK(before > 2.0);
  CHECK(after < 0.4 * before);
  CHECK(result.texture_weight == 1.0);
}

namespace {

// A face whose eyes and lips are not the model's mean: its own texture, painted as above, is
// mostly a smooth random pattern (smooth, so that painting and sampling it again keep it) that
// the appearance modes do not span.
Eigen::VectorXf unusual_texture(const TextureModel& texture, unsigned seed) {
  cv::RNG rng(seed);
  Eigen::VectorXf noise(texture.num_pixels());
  for (int j = 0; j < noise.size(); ++j) noise[j] = static_cast<float>(rng.gaussian(1.0));
  cv::Mat smooth = texture.to_frame_image(noise);
  cv::GaussianBlur(smooth, smooth, cv::Size(0, 0), 1.0);
  Eigen::VectorXf pattern = texture.sample(smooth, texture.warp().reference());
  const Eigen::MatrixXf& basis = texture.basis();
  pattern -= basis * (basis.transpose() * pattern);
  Eigen::VectorXf own = 0.3f * texture.mean() + pattern;
  normalise_texture(own);
  return own;
}

}  // namespace

TEST_CASE("a face's own texture as the template: the texture term finds a face the model's mean does not describe") {
  const auto& s = setup();
  const LabelledImage& face = s.faces[2];
  const Eigen::VectorXf own = unusual_texture(s.texture, 7);
  const cv::Mat image = painted_face(s.texture, own, face);
  const FitOptions options = texture_only_options();
  const Fitter generic(s.model, s.experts, &s.texture, options);
  const Fitter with_own = generic.with_texture_template(own);
  CHECK(with_own.options().texture_weight == 1.0);
  CHECK(with_own.texture_descent() == TextureDescent::ProjectOut);

  ShapeParameters start = perturbed(s.model, face.shape, 2.0, 1.03, 0.03);
  start.params = 0.5 * s.model.project(face.shape).params;
  const double before = points_error(s.model.instance(start.params, start.pose), face.shape, 36, 68);
  const FitResult from_mean = generic.fit(image, start);
  const FitResult from_own = with_own.fit(image, start);
  const double mean_error = points_error(from_mean.shape, face.shape, 36, 68);
  const double own_error = points_error(from_own.shape, face.shape, 36, 68);
  INFO(before << " px -> " << mean_error << " px with the model's mean, " << own_error << " px with the own texture");
  CHECK(before > 2.0);
  CHECK(own_error < 0.4 * before);
  CHECK(own_error < mean_error);
  // The residual at the truth is (nearly) nothing against the face's own texture.
  const detail::TextureImage texture_image = detail::make_texture_image(image);
  const detail::TextureTerm term(s.texture, options.texture_modes);
  const detail::TextureTerm own_term = term.with_mean(own.cast<double>());
  INFO("cost at the truth: " << own_term.cost(texture_image, face.shape) << " against the own texture, "
                             << term.cost(texture_image, face.shape) << " against the mean");
  CHECK(own_term.cost(texture_image, face.shape) < 0.2 * term.cost(texture_image, face.shape));
  CHECK(own_term.num_modes() == term.num_modes());

  // A template of the wrong size or not finite is refused.
  CHECK_THROWS_AS(generic.with_texture_template(Eigen::VectorXf::Zero(own.size() - 1)), Error);
  Eigen::VectorXf not_finite = own;
  not_finite[0] = std::numeric_limits<float>::quiet_NaN();
  CHECK_THROWS_AS(generic.with_texture_template(not_finite), Error);
}

TEST_CASE("CLM + AAM recovers synthetic faces from perturbed starts") {
  const auto& s = setup();
  for (const bool adaptive : {false, true}) {
    FitOptions options;
    options.windows = {15, 9};
    options.method = FitMethod::ClmAam;
    options.texture_descent = TextureDescent::ProjectOut;
    options.texture_weight = 0.6;
    options.adaptive_texture_weight = adaptive;
    const Fitter fitter(s.model, s.experts, &s.texture, options);
    for (const auto& face : s.faces) {
      const ShapeParameters start = perturbed(s.model, face.shape, 5.0, 1.07, 0.08);
      const double before = mean_point_error(s.model.instance(start.params, start.pose), face.shape);
      const FitResult result = fitter.fit(face.image, start);
      const double after = mean_point_error(result.shape, face.shape);
      INFO("adaptive " << adaptive << ": " << before << " px -> " << after << " px, w " << result.texture_weight
                       << ", K " << result.texture_scale);
      CHECK(before > 4.0);
      // The adaptive weight grows towards 1 as the texture comes to match, which leaves the
      // landmarks the texture does not see (jaw, brows) to the prior: a looser bound.
      CHECK(after < (adaptive ? 1.5 : 1.0));
      CHECK(result.texture_scale > 0.0);
      CHECK(result.texture_weight > 0.0);
      CHECK(result.texture_weight <= 1.0);
      if (!adaptive) CHECK(result.texture_weight == 0.6);
    }
  }
}

TEST_CASE("the Clm method is unaffected by the texture model, and w = 0 is the plain CLM") {
  const auto& s = setup();
  FitOptions options;
  options.method = FitMethod::Clm;
  options.windows = {15, 9};
  const Fitter plain(s.model, s.experts, options);
  const Fitter with_texture(s.model, s.experts, &s.texture, options);
  options.method = FitMethod::ClmAam;
  options.texture_descent = TextureDescent::ProjectOut;
  options.texture_weight = 0.0;
  const Fitter zero_weight(s.model, s.experts, &s.texture, options);
  for (const auto& face : s.faces) {
    const ShapeParameters start = perturbed(s.model, face.shape, 4.0, 0.95, -0.05);
    const FitResult a = plain.fit(face.image, start);
    const FitResult b = with_texture.fit(face.image, start);
    const FitResult c = zero_weight.fit(face.image, start);
    CHECK(a.shape == b.shape);
    CHECK(a.shape == c.shape);
    CHECK(a.iterations == c.iterations);
    CHECK(a.cost == c.cost);
    CHECK(a.texture_cost == 0.0);
    CHECK(c.texture_cost > 0.0);
  }
}

TEST_CASE("texture options are validated") {
  FitOptions options;
  options.texture_weight = 1.5;
  CHECK_THROWS_AS(options.validate(), Error);
  options.texture_weight = -0.1;
  CHECK_THROWS_AS(options.validate(), Error);
  options = {};
  options.adaptive_texture_weight = true;
  options.texture_weight = 0.0;  // a = -ln 0
  CHECK_THROWS_AS(options.validate(), Error);
  options = {};
  options.texture_weight_update_iterations = -1;
  CHECK_THROWS_AS(options.validate(), Error);
  options = {};
  options.texture_scale_factor = 0.0;
  CHECK_THROWS_AS(options.validate(), Error);
  options = {};
  options.texture_levels = -1;
  CHECK_THROWS_AS(options.validate(), Error);
  options = {};
  options.texture_modes = -2;
  CHECK_THROWS_AS(options.validate(), Error);

  const auto& s = setup();
  options = {};
  options.method = FitMethod::ClmAam;
  options.texture_descent = TextureDescent::ProjectOut;
  CHECK_THROWS_AS(Fitter(s.model, s.experts, options), Error);
  CHECK_THROWS_AS(Fitter(s.model, s.experts, nullptr, options), Error);
  const TextureModel empty;
  CHECK_THROWS_AS(Fitter(s.model, s.experts, &empty, options), Error);
  CHECK_NOTHROW(Fitter(s.model, s.experts, &s.texture, options));
  options.method = FitMethod::Clm;
  CHECK_NOTHROW(Fitter(s.model, s.experts, nullptr, options));
  // The learned descent needs a regressor over the texture model's pixels.
  options.method = FitMethod::ClmAam;
  options.texture_descent = TextureDescent::Learned;
  CHECK_THROWS_WITH(Fitter(s.model, s.experts, &s.texture, nullptr, options), Catch::Contains("texture regressor"));
  // Auto takes the learned step when there is a regressor, else the paper's.
  options.texture_descent = TextureDescent::Auto;
  CHECK(Fitter(s.model, s.experts, &s.texture, nullptr, options).texture_descent() == TextureDescent::ProjectOut);
}

TEST_CASE("the learned texture term pulls each landmark by the regressor's correction, turned with the face") {
  const auto& s = setup();
  const int points = s.model.num_points();
  // No weights, only a bias: the same correction whatever the texture, in the model frame.
  Eigen::MatrixXf weights = Eigen::MatrixXf::Zero(s.texture.num_pixels() + 1, 2 * points);
  Eigen::VectorXf variance(2 * points);
  for (int i = 0; i < points; ++i) {
    weights(s.texture.num_pixels(), 2 * i) = 0.02f;
    weights(s.texture.num_pixels(), 2 * i + 1) = -0.01f;
    variance(2 * i) = 1.0f + 0.1f * static_cast<float>(i % 5);
    variance(2 * i + 1) = 2.0f;
  }
  TextureFeatureOptions intensities;
  intensities.gradient_histograms = false;
  intensities.shape_weight = 0.0;
  const TextureRegressor regressor(s.texture, intensities, weights, variance);
  const detail::TextureTerm term(s.texture, 0, &regressor, s.model.mean_shape());
  const LabelledImage& face = s.faces[0];
  const detail::TextureImage image = detail::make_texture_image(face.image);
  // The face turned and scaled, so that the model-frame correction must turn with it.
  const Shape2D shape = SimilarityTransform::from_scale_rotation(1.1, 0.3, 5.0, -3.0).apply(face.shape);
  const SimilarityTransform pose = align_similarity(s.model.mean_shape(), shape);
  const Eigen::Vector2d expected(pose.a * 0.02 + pose.b * 0.01, pose.b * 0.02 - pose.a * 0.01);

  // Theta = the landmark coordinates: the Gauss-Newton step is the correction itself.
  const Eigen::Index unknowns = 2 * points;
  const Eigen::MatrixXd identity = Eigen::MatrixXd::Identity(unknowns, unknowns);
  const detail::TextureLinearisation lin = term.linearise_learned(image, shape, identity, unknowns);
  REQUIRE(lin.valid);
  const Eigen::VectorXd step = -lin.hessian.ldlt().solve(lin.gradient);
  double cost = 0.0;
  for (int i = 0; i < points; ++i) {
    CHECK(step(2 * i) == Approx(expected.x()).epsilon(1e-6));
    CHECK(step(2 * i + 1) == Approx(expected.y()).epsilon(1e-6));
    cost += 0.5 * (expected.x() * expected.x() / variance(2 * i) + expected.y() * expected.y() / variance(2 * i + 1));
  }
  CHECK(lin.cost == Approx(cost).epsilon(1e-5));
  CHECK(lin.full_trace == Approx(lin.hessian.trace()).epsilon(1e-12));
  CHECK(term.linearise_learned(image, shape, identity, 4).full_trace == Approx(lin.hessian.trace()).epsilon(1e-12));
  // A flat image says nothing: no pull.
  const detail::TextureImage flat = detail::make_texture_image(cv::Mat(face.image.size(), CV_8U, cv::Scalar(90)));
  CHECK_FALSE(term.linearise_learned(flat, shape, identity, unknowns).valid);
}

TEST_CASE("a texture regressor trained on the CLM's fits of synthetic faces brings held-out fits closer") {
  const auto& s = setup();
  const auto training = synthetic_blob_faces(s.model, 40, 32);
  TextureRegressorTrainingOptions options;
  options.starts_per_face = 4;
  options.occluded_starts_per_face = 0;  // the faces seen whole (occluded ones below)
  options.fit.windows = {15, 9};
  TextureRegressorSummary summary;
  options.texture = {};  // the setup's texture frame: the eyes and lips of the blob faces
  const TextureRegressor regressor = train_texture_regressor(training, s.model, s.experts, options, &summary);
  REQUIRE(regressor.num_pixels() == s.texture.num_pixels());
  CHECK(summary.training_fits == 40 * 2 * 4);
  INFO("training fits: " << 100 * summary.fitted_nme << "% -> " << 100 * summary.corrected_nme << "%");
  CHECK(summary.corrected_nme < 0.8 * summary.fitted_nme);

  FitOptions clm;
  clm.method = FitMethod::Clm;
  clm.windows = options.fit.windows;
  FitOptions learned = clm;
  learned.method = FitMethod::ClmAam;
  learned.texture_descent = TextureDescent::Learned;
  learned.texture_weight = 0.5;
  const Fitter plain(s.model, s.experts, clm);
  const Fitter with_texture(s.model, s.experts, nullptr, &regressor, learned);
  CHECK(with_texture.texture_descent() == TextureDescent::Learned);
  const auto held_out = synthetic_blob_faces(s.model, 12, 34);
  double plain_error = 0.0, texture_error = 0.0;
  for (const auto& face : held_out) {
    const ShapeParameters start = perturbed(s.model, face.shape, 3.0, 1.04, 0.04);
    plain_error += mean_point_error(plain.fit(face.image, start).shape, face.shape);
    texture_error += mean_point_error(with_texture.fit(face.image, start).shape, face.shape);
  }
  INFO("held-out mean point error: clm " << plain_error / 12 << " px, clm+aam (learned) " << texture_error / 12
                                         << " px");
  // The CLM already fits these clean faces to about 0.6 px, so there is little left to correct
  // (measured: 6% closer); on real faces it is 7-8% (docs/results.md).
  CHECK(texture_error < plain_error);

  // With fits of the faces behind an occluder besides: one more fit per face and mirror, which
  // the correction still brings closer.
  TextureRegressorTrainingOptions occluded = options;
  occluded.starts_per_face = 1;
  occluded.occluded_starts_per_face = 1;
  TextureRegressorSummary occluded_summary;
  train_texture_regressor(training, s.model, s.experts, occluded, &occluded_summary);
  CHECK(occluded_summary.training_fits == 40 * 2 * 2);
  CHECK(occluded_summary.corrected_nme < occluded_summary.fitted_nme);
  occluded.occluded_starts_per_face = -1;
  CHECK_THROWS_AS(occluded.validate(), Error);

  // Too few faces to learn from.
  const std::vector<LabelledImage> few(training.begin(), training.begin() + 5);
  CHECK_THROWS_AS(train_texture_regressor(few, s.model, s.experts, options), Error);
  options.ridge = 0.0;
  CHECK_THROWS_AS(options.validate(), Error);
}

TEST_CASE("a fine texture regressor trained on the learned step's fits, and its step, bring fits closer still") {
  const auto& s = setup();
  const auto training = synthetic_blob_faces(s.model, 40, 32);
  TextureRegressorTrainingOptions options;
  options.starts_per_face = 4;
  options.occluded_starts_per_face = 0;  // the faces seen whole
  options.fit.windows = {15, 9};
  options.texture = {};  // the setup's texture frame
  const TextureRegressor first = train_texture_regressor(training, s.model, s.experts, options);
  // The second learns from the fits that end in the first one's step, in a finer frame.
  TextureRegressorTrainingOptions fine_options = options;
  fine_options.texture.region = TextureRegion::Face;
  fine_options.texture.frame_inter_ocular = 30.0;
  TextureRegressorSummary summary;
  const TextureRegressor fine =
      train_texture_regressor(training, s.model, s.experts, fine_options, &summary, {}, &first);
  CHECK(summary.training_fits == 40 * 2 * 4);
  CHECK(fine.num_pixels() > first.num_pixels());
  INFO("training fits: " << 100 * summary.fitted_nme << "% -> " << 100 * summary.corrected_nme << "%");
  CHECK(summary.corrected_nme < summary.fitted_nme);

  FitOptions learned;
  learned.windows = options.fit.windows;
  learned.texture_descent = TextureDescent::Learned;
  const Fitter fitter(s.model, s.experts, nullptr, &first, learned);
  const FineTextureStep step(s.model, s.experts, &fine, learned);
  REQUIRE(step.active());
  const auto held_out = synthetic_blob_faces(s.model, 12, 34);
  double before = 0.0, after = 0.0;
  for (const auto& face : held_out) {
    const FitResult fit = fitter.fit(face.image, perturbed(s.model, face.shape, 3.0, 1.04, 0.04));
    const FitResult moved = step.apply(face.image, fit);
    before += mean_point_error(fit.shape, face.shape);
    after += mean_point_error(moved.shape, face.shape);
  }
  INFO("held-out mean point error: " << before / 12 << " px -> " << after / 12 << " px with the fine step");
  CHECK(after < before);

  // Inactive without a regressor, when disabled, and after a fit that asks for no learned step.
  CHECK_FALSE(FineTextureStep(s.model, s.experts, nullptr, learned).active());
  FineTextureStepOptions off;
  off.enabled = false;
  CHECK_FALSE(FineTextureStep(s.model, s.experts, &fine, learned, off).active());
  FitOptions clm = learned;
  clm.method = FitMethod::Clm;
  CHECK_FALSE(FineTextureStep(s.model, s.experts, &fine, clm).active());
  FitOptions project_out = learned;
  project_out.texture_descent = TextureDescent::ProjectOut;
  CHECK_FALSE(FineTextureStep(s.model, s.experts, &fine, project_out).active());
  // A failed fit is returned as it is.
  FitResult failed;
  failed.status = FitStatus::BadStart;
  failed.shape = held_out[0].shape;
  CHECK(step.apply(held_out[0].image, failed).shape == failed.shape);
  // Its options.
  FineTextureStepOptions bad;
  bad.window = 4;
  CHECK_THROWS_WITH(bad.validate(), Catch::Contains("window must be odd"));
  bad = {};
  bad.texture_weight = 0.0;
  CHECK_THROWS_WITH(FineTextureStep(s.model, s.experts, &fine, learned, bad), Catch::Contains("texture weight"));
}
