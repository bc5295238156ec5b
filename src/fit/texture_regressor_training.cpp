#include "facetrack/fit/texture_regressor_training.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <random>
#include <set>

#include "facetrack/core/error.hpp"
#include "facetrack/core/evaluation.hpp"
#include "facetrack/core/landmarks.hpp"
#include "texture_term.hpp"

namespace facetrack {

void TextureRegressorTrainingOptions::validate() const {
  if (starts_per_face < 1 || starts_per_face > 100)
    throw Error("texture regressor training: starts_per_face must be in [1, 100]");
  if (occluded_starts_per_face < 0 || occluded_starts_per_face > 100)
    throw Error("texture regressor training: occluded_starts_per_face must be in [0, 100]");
  for (double sd : {shape_sd, scale_sd, rotation_sd_degrees, translation_sd})
    if (!(sd >= 0.0 && sd < 10.0)) throw Error("texture regressor training: start errors must be in [0, 10)");
  if (!(ridge > 0.0 && std::isfinite(ridge))) throw Error("texture regressor training: ridge must be positive");
  texture.validate();
  features.validate();
  fit.validate();
}

namespace {

// One training fit: the features of its texture residual t - A0, the correction it needed
// (truth - fit, x0, y0, x1, ... in the fit's mean-shape frame), and for the summary the fit and
// the truth (image coordinates), the image-to-model-frame similarity and the face's index in the
// images.
struct TrainingFit {
  Eigen::VectorXf features;  // float: tens of thousands of fits are held at once
  Eigen::VectorXd target;
  Shape2D fitted, truth;
  SimilarityTransform model_frame;
  int face = 0;
};

Eigen::VectorXd flatten(const Shape2D& shape) {
  Eigen::VectorXd v(shape.size());
  for (Eigen::Index i = 0; i < shape.rows(); ++i) v.segment<2>(2 * i) = shape.row(i).transpose();
  return v;
}

// The face behind an occluder of random height, tilt, grey, shading and noise
// (TextureRegressorTrainingOptions::occluded_starts_per_face).
cv::Mat random_occlusion(const cv::Mat& image, const Shape2D& truth, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  LowerFaceOccluder occluder;
  occluder.height = 0.1 + 0.5 * unit(rng);
  occluder.tilt_degrees = 40.0 * unit(rng) - 20.0;
  occluder.level = 20.0 + 215.0 * unit(rng);
  occluder.shading = 80.0 * unit(rng) - 40.0;
  occluder.noise = 12.0 * unit(rng);
  return occlude_lower_face(image, truth, occluder, rng());
}

// The fits of every face and mirror from starts near the truth, and their residuals: the plain
// CLM's, or with `first_stage` clm+aam's with its learned step.
std::vector<TrainingFit> training_fits(const std::vector<LabelledImage>& images, const ShapeModel& shape_model,
                                       const TextureModel& texture_model, const PatchExperts& patch_experts,
                                       const TextureRegressorTrainingOptions& options,
                                       const TextureRegressor* first_stage,
                                       const std::function<void(int, int)>& progress) {
  FitOptions fit_options = options.fit;
  fit_options.method = first_stage ? FitMethod::ClmAam : FitMethod::Clm;
  if (first_stage) fit_options.texture_descent = TextureDescent::Learned;
  const Fitter fitter(shape_model, patch_experts, nullptr, first_stage, fit_options);
  const detail::TextureTerm term(texture_model, 0);
  const ReferenceFrame& frame = patch_experts.scale(patch_experts.num_scales() - 1).frame;
  const Shape2D mean_shape = shape_model.mean_shape();
  const Eigen::Index points = shape_model.num_points();

  // The fits of every face and mirror, in a fixed order whatever the threads.
  const int copies = options.mirroring.enabled ? 2 : 1;
  const int total = static_cast<int>(images.size());
  std::vector<std::vector<TrainingFit>> fits(images.size());
  std::atomic<int> done{0};
#pragma omp parallel for schedule(dynamic)
  for (int k = 0; k < total; ++k) {
    const LabelledImage& item = images[static_cast<std::size_t>(k)];
    if (item.image.empty() || item.shape.rows() != points) continue;
    std::mt19937_64 rng(options.seed * 1000003u + static_cast<std::uint64_t>(k));
    std::normal_distribution<double> normal(0.0, 1.0);
    for (int copy = 0; copy < copies; ++copy) {
      cv::Mat image = item.image;
      Shape2D truth = item.shape;
      if (copy == 1) std::tie(image, truth) = mirror(item.image, item.shape, options.mirroring.label_x_offset);
      const ShapeParameters projected = shape_model.project(truth);
      const double inter_ocular = ibug68::inter_ocular_distance(truth);
      for (int s = 0; s < options.starts_per_face + options.occluded_starts_per_face; ++s) {
        // The occluded fits' draws follow the others', which stay as without them.
        const cv::Mat seen = s < options.starts_per_face ? image : random_occlusion(image, truth, rng);
        ShapeParameters start = projected;
        for (Eigen::Index m = 0; m < start.params.size(); ++m)
          start.params(m) += options.shape_sd * std::sqrt(shape_model.eigenvalues()(m)) * normal(rng);
        const double scale = std::exp(options.scale_sd * normal(rng));
        const double angle = options.rotation_sd_degrees * M_PI / 180.0 * normal(rng);
        const SimilarityTransform turn = SimilarityTransform::from_scale_rotation(scale, angle, 0.0, 0.0);
        const Eigen::Vector2d centre = truth.colwise().mean().transpose();
        const SimilarityTransform about_centre =
            SimilarityTransform::from_scale_rotation(1.0, 0.0, centre.x(), centre.y()) * turn *
            SimilarityTransform::from_scale_rotation(1.0, 0.0, -centre.x(), -centre.y());
        start.pose = about_centre * start.pose;
        start.pose.tx += options.translation_sd * inter_ocular * normal(rng);
        start.pose.ty += options.translation_sd * inter_ocular * normal(rng);
        const FitResult fit = fitter.fit(seen, start);
        if (fit.failed()) continue;

        // Sampled as the fitter's finest level samples it.
        const SimilarityTransform to_frame = frame.image_to_frame(fit.params.pose);
        const detail::TextureImage texture_image =
            detail::make_texture_image(frame.warp(seen, to_frame), fit_options.texture_blur);
        const Shape2D fitted_in_frame = to_frame.apply(fit.shape);
        double deviation = 0.0;
        const Eigen::VectorXd residual = term.residual(texture_image, fitted_in_frame, &deviation);
        if (deviation <= 1e-6) continue;
        TrainingFit f;
        f.features = TextureRegressor::compute_features(texture_model, options.features, residual, fitted_in_frame)
                         .cast<float>();
        // The correction in the mean shape's frame of the fitted shape.
        const SimilarityTransform to_model = align_similarity(mean_shape, fit.shape).inverse();
        f.target = flatten(to_model.apply(truth)) - flatten(to_model.apply(fit.shape));
        f.model_frame = to_model;
        f.fitted = fit.shape;
        f.truth = truth;
        f.face = k;
        fits[static_cast<std::size_t>(k)].push_back(std::move(f));
      }
    }
    const int now = ++done;
    if (progress) {
#pragma omp critical(texture_regressor_progress)
      progress(now, total);
    }
  }

  std::vector<TrainingFit> samples;
  for (auto& face : fits)
    for (auto& f : face) samples.push_back(std::move(f));
  return samples;
}

// Ridge regression from the residuals' features to the corrections.
TextureRegressor solve(TextureModel texture, const std::vector<TrainingFit>& samples,
                       const TextureRegressorTrainingOptions& options, TextureRegressorSummary* summary) {
  const Eigen::Index outputs = samples.front().target.size();
  const Eigen::Index points = outputs / 2;
  const Eigen::Index features = TextureRegressor::num_features(texture, options.features) + 1;
  const auto feature = [&](const TrainingFit& f) {
    Eigen::VectorXd x(features);
    x << f.features.cast<double>(), 1.0;
    return x;
  };

  // Ridge regression: (X^T X + lambda I) R = X^T Y, the bias unpenalised.
  Eigen::MatrixXd xtx = Eigen::MatrixXd::Zero(features, features);
  Eigen::MatrixXd xty = Eigen::MatrixXd::Zero(features, outputs);
  double energy = 0.0;
  const double count = static_cast<double>(samples.size());
  // In blocks of samples, so that the products run as matrix-matrix kernels: a fine frame has
  // ten thousand features, and one rank-1 update per fit would take minutes.
  constexpr std::size_t kBlock = 1024;
  for (std::size_t first = 0; first < samples.size(); first += kBlock) {
    const std::size_t rows = std::min(kBlock, samples.size() - first);
    Eigen::MatrixXd x(features, static_cast<Eigen::Index>(rows));
    Eigen::MatrixXd y(outputs, static_cast<Eigen::Index>(rows));
    for (std::size_t r = 0; r < rows; ++r) {
      x.col(static_cast<Eigen::Index>(r)) = feature(samples[first + r]);
      y.col(static_cast<Eigen::Index>(r)) = samples[first + r].target;
    }
    xtx.selfadjointView<Eigen::Lower>().rankUpdate(x);
    xty.noalias() += x * y.transpose();
    energy += x.squaredNorm();
  }
  xtx = xtx.selfadjointView<Eigen::Lower>();
  xtx.diagonal().head(features - 1).array() += options.ridge * energy / count;
  const Eigen::MatrixXd weights = xtx.llt().solve(xty);
  if (!weights.allFinite()) throw Error("texture regressor training: the regression is degenerate");
  // What the prediction leaves, per output: the landmarks it knows little about pull less.
  Eigen::VectorXd left = Eigen::VectorXd::Zero(outputs);
  for (const TrainingFit& f : samples) left += (f.target - weights.transpose() * feature(f)).cwiseAbs2();
  left /= count;
  left = left.cwiseMax(1e-12);
  TextureRegressor regressor(std::move(texture), options.features, weights.cast<float>(), left.cast<float>(),
                             static_cast<int>(samples.size()));

  if (summary) {
    summary->training_fits = static_cast<int>(samples.size());
    double before = 0.0, after = 0.0;
    for (const TrainingFit& f : samples) {
      // The target is truth - fit in the fit's model frame, so the correction moves the fit there.
      const SimilarityTransform to_model = f.model_frame;
      const Eigen::VectorXd moved = flatten(to_model.apply(f.fitted)) + weights.transpose() * feature(f);
      Shape2D corrected(points, 2);
      for (Eigen::Index i = 0; i < points; ++i) corrected.row(i) = moved.segment<2>(2 * i).transpose();
      before += inter_ocular_nme(f.fitted, f.truth);
      after += inter_ocular_nme(to_model.inverse().apply(corrected), f.truth);
    }
    summary->fitted_nme = before / count;
    summary->corrected_nme = after / count;
  }
  return regressor;
}

}  // namespace

TextureRegressor train_texture_regressor(const std::vector<LabelledImage>& images, const ShapeModel& shape_model,
                                         const PatchExperts& patch_experts,
                                         const TextureRegressorTrainingOptions& options,
                                         TextureRegressorSummary* summary,
                                         const std::function<void(int, int)>& progress,
                                         const TextureRegressor* first_stage) {
  options.validate();
  if (shape_model.empty() || patch_experts.empty())
    throw Error("texture regressor training: needs the shape model and the patch experts");
  if (patch_experts.num_landmarks() != shape_model.num_points())
    throw Error("texture regressor training: the models disagree on the landmarks");
  if (options.occluded_starts_per_face > 0 && shape_model.num_points() != ibug68::kNumPoints)
    throw Error("texture regressor training: occluded starts need the iBUG 68-point markup (the chin and the nose)");
  // The frame and the mean texture A0 at the truth; the modes are not used.
  TextureModelTrainingOptions texture_options = options.texture;
  texture_options.mirroring = options.mirroring;
  const TextureModel trained = train_texture_model(images, shape_model, texture_options);
  TextureModel texture(trained.warp(), trained.mask_pixels(), trained.mean(), Eigen::MatrixXf(trained.num_pixels(), 0),
                       Eigen::VectorXf(), 0.0, trained.training_images());
  const std::vector<TrainingFit> samples =
      training_fits(images, shape_model, texture, patch_experts, options, first_stage, progress);
  std::set<int> faces;
  for (const auto& f : samples) faces.insert(f.face);
  if (faces.size() < static_cast<std::size_t>(kTextureRegressorMinFaces))
    throw Error("texture regressor training: " + std::to_string(faces.size()) + " usable faces, fewer than the " +
                std::to_string(kTextureRegressorMinFaces) + " needed");
  return solve(std::move(texture), samples, options, summary);
}

}  // namespace facetrack
