#include "facetrack/models/texture_regressor.hpp"

#include <cmath>
#include <cstdio>
#include <string>

#include "facetrack/core/error.hpp"
#include "facetrack/core/landmarks.hpp"
#include "facetrack/core/model_file.hpp"
#include "gradient_histograms.hpp"

namespace facetrack {

namespace {
// Far beyond any texture frame or markup, so that a corrupt size is refused before allocating.
constexpr Eigen::Index kMaxPixels = 1'000'000;
constexpr Eigen::Index kMaxPoints = 1000;
constexpr int kMaxCellSize = 64;
constexpr int kMaxOrientationBins = 64;
}  // namespace

void TextureFeatureOptions::validate() const {
  if (cell_size < 2 || cell_size > kMaxCellSize)
    throw Error("texture features: cell_size must be in [2, " + std::to_string(kMaxCellSize) + "]");
  if (orientation_bins < 2 || orientation_bins > kMaxOrientationBins)
    throw Error("texture features: orientation_bins must be in [2, " + std::to_string(kMaxOrientationBins) + "]");
  if (!(histogram_weight > 0.0 && std::isfinite(histogram_weight)))
    throw Error("texture features: histogram_weight must be positive");
  if (!(shape_weight >= 0.0 && std::isfinite(shape_weight)))
    throw Error("texture features: shape_weight must be 0 or positive");
}

std::string to_string(const TextureFeatureOptions& features) {
  std::string text = "intensities";
  char part[128];
  if (features.gradient_histograms) {
    std::snprintf(part, sizeof part, " + gradient histograms (%d px cells, %d bins, weight %g)", features.cell_size,
                  features.orientation_bins, features.histogram_weight);
    text += part;
  }
  if (features.shape_weight > 0.0) {
    std::snprintf(part, sizeof part, " + the fitted shape (weight %g)", features.shape_weight);
    text += part;
  }
  return text;
}

int TextureRegressor::num_features(const TextureModel& texture, const TextureFeatureOptions& features) {
  int count = texture.num_pixels();
  if (features.gradient_histograms)
    count += detail::gradient_histogram_size(texture, features.cell_size, features.orientation_bins);
  if (features.shape_weight > 0.0) count += 2 * static_cast<int>(texture.warp().reference().rows());
  return count;
}

TextureRegressor::TextureRegressor(TextureModel texture, TextureFeatureOptions features, Eigen::MatrixXf weights,
                                   Eigen::VectorXf residual_variance, int training_fits)
    : texture_(std::move(texture)),
      features_(features),
      weights_(std::move(weights)),
      residual_variance_(std::move(residual_variance)),
      training_fits_(training_fits) {
  if (texture_.empty() && weights_.size() == 0 && residual_variance_.size() == 0) return;
  if (texture_.empty()) throw Error("texture regressor: no texture frame");
  features_.validate();
  if (weights_.rows() < 2 || weights_.rows() > kMaxPixels + 1 || weights_.cols() < 4 ||
      weights_.cols() > 2 * kMaxPoints || weights_.cols() % 2 != 0)
    throw Error("texture regressor: impossible weight matrix size");
  if (!weights_.allFinite()) throw Error("texture regressor: non-finite weights");
  if (residual_variance_.size() != weights_.cols() || !residual_variance_.allFinite() ||
      !(residual_variance_.minCoeff() > 0.0f))
    throw Error("texture regressor: the residual variances must be positive, one per output");
  if (training_fits_ < 0) throw Error("texture regressor: negative training count");
  if (weights_.rows() != num_features(texture_, features_) + 1)
    throw Error("texture regressor: the weights do not match the features of the texture frame");
  if (num_points() != texture_.warp().reference().rows())
    throw Error("texture regressor: the weights do not match the texture frame's landmarks");
}

Eigen::VectorXd TextureRegressor::compute_features(const TextureModel& texture, const TextureFeatureOptions& features,
                                                   const Eigen::VectorXd& residual, const Shape2D& fitted) {
  if (residual.size() != texture.num_pixels())
    throw Error("texture regressor: the texture has the wrong number of pixels");
  const Shape2D& reference = texture.warp().reference();
  if (features.shape_weight > 0.0 && fitted.rows() != reference.rows())
    throw Error("texture regressor: the fitted shape has the wrong number of landmarks");
  Eigen::VectorXd histograms;
  if (features.gradient_histograms) {
    const Eigen::VectorXd t = residual + texture.mean().cast<double>();
    histograms = features.histogram_weight *
                 detail::gradient_histograms(texture, t, features.cell_size, features.orientation_bins);
  }
  Eigen::VectorXd shape;
  if (features.shape_weight > 0.0) {
    const Shape2D aligned = align_similarity(fitted, reference).apply(fitted) - reference;
    shape = features.shape_weight / ibug68::inter_ocular_distance(reference) * as_vector(aligned);
  }
  Eigen::VectorXd out(residual.size() + histograms.size() + shape.size());
  out << residual, histograms, shape;
  return out;
}

Shape2D TextureRegressor::predict(const Eigen::VectorXd& residual, const Shape2D& fitted) const {
  const Eigen::VectorXd x = features(residual, fitted);
  const Eigen::Index count = num_features();
  const Eigen::VectorXd flat =
      weights_.topRows(count).cast<double>().transpose() * x + weights_.row(count).transpose().cast<double>();
  Shape2D correction(num_points(), 2);
  for (Eigen::Index i = 0; i < correction.rows(); ++i) {
    correction(i, 0) = flat(2 * i);
    correction(i, 1) = flat(2 * i + 1);
  }
  return correction;
}

void TextureRegressor::write(ModelFile& file, const TextureRegressorTags& tags) const {
  texture_.write(file, tags.texture_frame);
  ByteWriter out;
  out.i32(training_fits_);
  out.i32(features_.gradient_histograms ? 1 : 0);
  out.i32(features_.cell_size);
  out.i32(features_.orientation_bins);
  out.f64(features_.histogram_weight);
  out.f64(features_.shape_weight);
  out.matrix_f32(weights_);
  out.matrix_f32(residual_variance_);
  file.add(tags.regression, kSectionVersion, out);
}

TextureRegressor TextureRegressor::read(const ModelFile& file, const TextureRegressorTags& tags) {
  TextureModel texture = TextureModel::read(file, tags.texture_frame);
  ByteReader in = file.reader(tags.regression, kSectionVersion);
  const int training_fits = in.i32();
  if (training_fits < 0) in.fail("corrupt (negative training count)");
  TextureFeatureOptions features;
  features.gradient_histograms = false;  // version 1: the intensities only
  features.shape_weight = 0.0;           // versions 1 and 2: no shape features
  if (file.section(tags.regression).version >= 2) {
    const int histograms = in.i32();
    if (histograms != 0 && histograms != 1) in.fail("corrupt (bad feature choice)");
    features.gradient_histograms = histograms == 1;
    features.cell_size = in.i32();
    features.orientation_bins = in.i32();
    features.histogram_weight = in.f64();
    if (file.section(tags.regression).version >= 3) features.shape_weight = in.f64();
    try {
      features.validate();
    } catch (const Error& e) {
      in.fail(std::string("corrupt (") + e.what() + ")");
    }
  }
  Eigen::MatrixXf weights = in.matrix_f32();
  const Eigen::MatrixXf variance = in.matrix_f32();
  in.expect_end();
  if (weights.size() == 0) in.fail("corrupt (no weights)");
  if (weights.rows() < 2 || weights.cols() < 4 || weights.cols() % 2 != 0)
    in.fail("corrupt (impossible weight matrix size)");
  if (variance.cols() != 1 || variance.rows() != weights.cols() || !(variance.minCoeff() > 0.0f))
    in.fail("corrupt (bad residual variances)");
  if (weights.rows() != num_features(texture, features) + 1 || weights.cols() != 2 * texture.warp().reference().rows())
    in.fail("corrupt (the weights do not match the features of its texture frame " + tag_string(tags.texture_frame) +
            ")");
  return TextureRegressor(std::move(texture), features, std::move(weights), variance.col(0), training_fits);
}

}  // namespace facetrack
