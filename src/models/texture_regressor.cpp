#include "facetrack/texture_regressor.hpp"

#include "facetrack/error.hpp"
#include "facetrack/model_file.hpp"

namespace facetrack {

namespace {
const SectionTag kTextureRegressorTag = make_tag("TXRG");
// Far beyond any texture frame or markup, so that a corrupt size is refused before allocating.
constexpr Eigen::Index kMaxPixels = 1'000'000;
constexpr Eigen::Index kMaxPoints = 1000;
}  // namespace

TextureRegressor::TextureRegressor(TextureModel texture, Eigen::MatrixXf weights, Eigen::VectorXf residual_variance,
                                   int training_fits)
    : texture_(std::move(texture)),
      weights_(std::move(weights)),
      residual_variance_(std::move(residual_variance)),
      training_fits_(training_fits) {
  if (texture_.empty() && weights_.size() == 0 && residual_variance_.size() == 0) return;
  if (texture_.empty()) throw Error("texture regressor: no texture frame");
  if (weights_.rows() < 2 || weights_.rows() > kMaxPixels + 1 || weights_.cols() < 4 ||
      weights_.cols() > 2 * kMaxPoints || weights_.cols() % 2 != 0)
    throw Error("texture regressor: impossible weight matrix size");
  if (!weights_.allFinite()) throw Error("texture regressor: non-finite weights");
  if (residual_variance_.size() != weights_.cols() || !residual_variance_.allFinite() ||
      !(residual_variance_.minCoeff() > 0.0f))
    throw Error("texture regressor: the residual variances must be positive, one per output");
  if (training_fits_ < 0) throw Error("texture regressor: negative training count");
  if (weights_.rows() != texture_.num_pixels() + 1)
    throw Error("texture regressor: the weights do not match the texture frame's pixels");
  if (num_points() != texture_.warp().reference().rows())
    throw Error("texture regressor: the weights do not match the texture frame's landmarks");
}

Shape2D TextureRegressor::predict(const Eigen::VectorXd& residual) const {
  if (residual.size() != num_pixels()) throw Error("texture regressor: the texture has the wrong number of pixels");
  const Eigen::Index pixels = num_pixels();
  const Eigen::VectorXd flat =
      weights_.topRows(pixels).cast<double>().transpose() * residual + weights_.row(pixels).transpose().cast<double>();
  Shape2D correction(num_points(), 2);
  for (Eigen::Index i = 0; i < correction.rows(); ++i) {
    correction(i, 0) = flat(2 * i);
    correction(i, 1) = flat(2 * i + 1);
  }
  return correction;
}

void TextureRegressor::write(ModelFile& file) const {
  texture_.write(file, "TXRF");
  ByteWriter out;
  out.i32(training_fits_);
  out.matrix_f32(weights_);
  out.matrix_f32(residual_variance_);
  file.add(kTextureRegressorTag, kSectionVersion, out);
}

TextureRegressor TextureRegressor::read(const ModelFile& file) {
  TextureModel texture = TextureModel::read(file, "TXRF");
  ByteReader in = file.reader(kTextureRegressorTag, kSectionVersion);
  const int training_fits = in.i32();
  if (training_fits < 0) in.fail("corrupt (negative training count)");
  Eigen::MatrixXf weights = in.matrix_f32();
  const Eigen::MatrixXf variance = in.matrix_f32();
  in.expect_end();
  if (weights.size() == 0) in.fail("corrupt (no weights)");
  if (weights.rows() < 2 || weights.cols() < 4 || weights.cols() % 2 != 0)
    in.fail("corrupt (impossible weight matrix size)");
  if (variance.cols() != 1 || variance.rows() != weights.cols() || !(variance.minCoeff() > 0.0f))
    in.fail("corrupt (bad residual variances)");
  if (weights.rows() != texture.num_pixels() + 1 || weights.cols() != 2 * texture.warp().reference().rows())
    in.fail("corrupt (the weights do not match the texture frame TXRF)");
  return TextureRegressor(std::move(texture), std::move(weights), variance.col(0), training_fits);
}

}  // namespace facetrack
