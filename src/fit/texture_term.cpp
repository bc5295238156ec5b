#include "texture_term.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <opencv2/imgproc.hpp>

#include "facetrack/core/check.hpp"
#include "facetrack/core/error.hpp"

namespace facetrack::detail {

TextureImage make_texture_image(const cv::Mat& image, double blur_sigma) {
  if (image.empty() || image.channels() != 1) throw Error("texture term: the image must be one-channel");
  TextureImage out;
  image.convertTo(out.grey, CV_32F);
  if (blur_sigma > 0.0)
    cv::GaussianBlur(out.grey, out.grey, cv::Size(0, 0), blur_sigma, blur_sigma, cv::BORDER_REPLICATE);
  cv::Sobel(out.grey, out.dx, CV_32F, 1, 0, 3, 1.0 / 8.0, 0.0, cv::BORDER_REPLICATE);
  cv::Sobel(out.grey, out.dy, CV_32F, 0, 1, 3, 1.0 / 8.0, 0.0, cv::BORDER_REPLICATE);
  return out;
}

namespace {

// Bilinear lookups of the same point in three float images of one size, clamped at the border
// like facetrack::bilinear; the corner indices and weights are computed once for the three.
struct BilinearPoint {
  int x0, y0, x1, y1;
  float fx, fy;

  BilinearPoint(const cv::Mat& image, double x, double y) {
    x = std::clamp(x, 0.0, static_cast<double>(image.cols - 1));
    y = std::clamp(y, 0.0, static_cast<double>(image.rows - 1));
    x0 = std::min(static_cast<int>(x), std::max(0, image.cols - 2));
    y0 = std::min(static_cast<int>(y), std::max(0, image.rows - 2));
    x1 = std::min(x0 + 1, image.cols - 1);
    y1 = std::min(y0 + 1, image.rows - 1);
    fx = static_cast<float>(x - x0);
    fy = static_cast<float>(y - y0);
  }

  float at(const cv::Mat& image) const {
    const float* top = image.ptr<float>(y0);
    const float* bottom = image.ptr<float>(y1);
    const float t = top[x0] + fx * (top[x1] - top[x0]);
    const float b = bottom[x0] + fx * (bottom[x1] - bottom[x0]);
    return t + fy * (b - t);
  }
};

}  // namespace

TextureTerm::TextureTerm(const TextureModel& model, int modes, const TextureRegressor* regressor, Shape2D mean_shape)
    : regressor_(regressor), mean_shape_(std::move(mean_shape)) {
  if (model.empty()) throw Error("texture term: the texture model is empty");
  const PiecewiseAffineWarp& warp = model.warp();
  num_landmarks_ = static_cast<int>(warp.reference().rows());
  vertices_.reserve(model.mask_pixels().size());
  weights_.reserve(model.mask_pixels().size());
  for (int index : model.mask_pixels()) {
    const PiecewiseAffineWarp::Pixel& pixel = warp.pixels()[static_cast<std::size_t>(index)];
    vertices_.push_back(warp.triangles()[static_cast<std::size_t>(pixel.triangle)]);
    weights_.push_back(pixel.barycentric);
  }
  index_landmark_pairs();
  mean_ = model.mean().cast<double>();
  const int kept = modes <= 0 ? model.num_modes() : std::min(modes, model.num_modes());
  basis_ = model.basis().leftCols(kept).cast<double>();
  basis_rows_ = basis_;
  basis_column_sums_ = basis_.colwise().sum();
  if (regressor_ && (regressor_->num_pixels() != num_pixels() || regressor_->num_points() != num_landmarks_ ||
                     mean_shape_.rows() != num_landmarks_))
    throw Error("texture term: the texture regressor does not belong to the texture model");
  if (regressor_) {
    const Eigen::Index features = regressor_->num_features();
    regressor_map_ = regressor_->weights().topRows(features).cast<double>();
    regressor_bias_ = regressor_->weights().row(features).transpose().cast<double>();
    target_weight_ = regressor_->residual_variance().cast<double>().cwiseInverse();
  }
}

TextureTerm TextureTerm::with_mean(Eigen::VectorXd mean) const {
  FACETRACK_CHECK(mean.size() == num_pixels());
  TextureTerm term = *this;
  term.mean_ = std::move(mean);
  return term;
}

void TextureTerm::index_landmark_pairs() {
  constexpr std::array<std::array<int, 2>, 6> kVertexPairs{{{0, 0}, {1, 1}, {2, 2}, {0, 1}, {0, 2}, {1, 2}}};
  std::map<std::array<int, 2>, int> index;
  pixel_pairs_.reserve(vertices_.size());
  pixel_pair_weights_.reserve(vertices_.size());
  for (std::size_t j = 0; j < vertices_.size(); ++j) {
    std::array<int, 6> pairs{};
    std::array<double, 6> products{};
    for (std::size_t p = 0; p < kVertexPairs.size(); ++p) {
      const int k = kVertexPairs[p][0], l = kVertexPairs[p][1];
      const int a = vertices_[j][k], b = vertices_[j][l];
      const std::array<int, 2> pair{std::min(a, b), std::max(a, b)};
      const auto [at, added] = index.emplace(pair, static_cast<int>(landmark_pairs_.size()));
      if (added) landmark_pairs_.push_back(pair);
      pairs[p] = at->second;
      // A repeated vertex (k != l, a == b) meets its diagonal block from both orders.
      products[p] = (k != l && a == b ? 2.0 : 1.0) * weights_[j][k] * weights_[j][l];
    }
    pixel_pairs_.push_back(pairs);
    pixel_pair_weights_.push_back(products);
  }
}

Eigen::VectorXd TextureTerm::sample(const TextureImage& image, const Shape2D& shape, double* deviation,
                                    Eigen::MatrixX2d* gradients) const {
  if (shape.rows() != num_landmarks_) throw Error("texture term: the shape has the wrong number of landmarks");
  const Eigen::Index n = num_pixels();
  Eigen::VectorXd values(n);
  if (gradients) gradients->resize(n, 2);
  for (Eigen::Index j = 0; j < n; ++j) {
    const auto& v = vertices_[static_cast<std::size_t>(j)];
    const auto& w = weights_[static_cast<std::size_t>(j)];
    const double x = w[0] * shape(v[0], 0) + w[1] * shape(v[1], 0) + w[2] * shape(v[2], 0);
    const double y = w[0] * shape(v[0], 1) + w[1] * shape(v[1], 1) + w[2] * shape(v[2], 1);
    const BilinearPoint p(image.grey, x, y);
    values(j) = p.at(image.grey);
    if (gradients) {
      (*gradients)(j, 0) = p.at(image.dx);
      (*gradients)(j, 1) = p.at(image.dy);
    }
  }
  // Normalised as TextureModel::sample does (zero mean, unit population variance).
  values.array() -= values.mean();
  const double sd = n > 0 ? std::sqrt(values.squaredNorm() / static_cast<double>(n)) : 0.0;
  if (sd > 1e-6)
    values /= sd;
  else
    values.setZero();
  if (deviation) *deviation = sd;
  return values;
}

double TextureTerm::cost(const TextureImage& image, const Shape2D& shape) const {
  const Eigen::VectorXd r = sample(image, shape) - mean_;
  return 0.5 * (r - basis_ * (basis_.transpose() * r)).squaredNorm();
}

namespace {

// d v / d theta transposed (U x N) for the raw samples v, given the image derivative at each
// sample: the landmark Jacobian J (2L x U) times the sparse M (2L x N) whose column j holds pixel
// j's barycentric weights times its image derivative (six non-zeros), SD_v = J^T M.
Eigen::MatrixXd raw_steepest_descent_transposed(const std::vector<std::array<int, 3>>& vertices,
                                                const std::vector<std::array<double, 3>>& weights,
                                                const Eigen::MatrixX2d& gradients, const Eigen::MatrixXd& jt) {
  const Eigen::Index n = gradients.rows();
  Eigen::MatrixXd sd(jt.rows(), n);
  for (Eigen::Index j = 0; j < n; ++j) {
    const auto& v = vertices[static_cast<std::size_t>(j)];
    const auto& w = weights[static_cast<std::size_t>(j)];
    const double gx = gradients(j, 0), gy = gradients(j, 1);
    // grad I . dW/dtheta, with dW/dtheta = sum_k w_k d s_k / d theta.
    sd.col(j) = (w[0] * gx) * jt.col(2 * v[0]) + (w[0] * gy) * jt.col(2 * v[0] + 1) + (w[1] * gx) * jt.col(2 * v[1]) +
                (w[1] * gy) * jt.col(2 * v[1] + 1) + (w[2] * gx) * jt.col(2 * v[2]) +
                (w[2] * gy) * jt.col(2 * v[2] + 1);
  }
  return sd;
}

// The normalisation's two corrections of a raw steepest-descent matrix (U x N): dt = (dv -
// mean(dv) 1^T - (dv t / N) t^T) / sigma; `mean` and `along_t` are the two U-vectors.
struct NormalisationTerms {
  Eigen::VectorXd mean;
  Eigen::VectorXd along_t;
};
NormalisationTerms normalisation_terms(const Eigen::MatrixXd& raw_sd, const Eigen::VectorXd& t) {
  return {raw_sd.rowwise().mean(), raw_sd * t / static_cast<double>(t.size())};
}
void normalise_steepest_descent(Eigen::MatrixXd& sd, const NormalisationTerms& terms, const Eigen::VectorXd& t,
                                double deviation) {
  sd.colwise() -= terms.mean;
  sd.noalias() -= terms.along_t * t.transpose();
  sd /= deviation;
}

// d t / d theta transposed (U x N), given the normalised texture t, the raw samples' deviation
// and the image derivative at each sample.
Eigen::MatrixXd steepest_descent_transposed(const std::vector<std::array<int, 3>>& vertices,
                                            const std::vector<std::array<double, 3>>& weights, const Eigen::VectorXd& t,
                                            double deviation, const Eigen::MatrixX2d& gradients,
                                            const Eigen::MatrixXd& shape_jacobian, Eigen::Index unknowns) {
  // Columns per landmark coordinate, so that each pixel's row is a sum of contiguous columns.
  const Eigen::MatrixXd jt = shape_jacobian.leftCols(unknowns).transpose();
  Eigen::MatrixXd sd = raw_steepest_descent_transposed(vertices, weights, gradients, jt);
  normalise_steepest_descent(sd, normalisation_terms(sd, t), t, deviation);
  return sd;
}

// x += wx a and y += wy a over n entries; the arrays do not overlap (restrict parameters, so
// that the compiler vectorises the loop rather than checking for overlap at every pixel).
void add_scaled_pair(double* __restrict x, double* __restrict y, const double* __restrict a, double wx, double wy,
                     Eigen::Index n) {
  for (Eigen::Index q = 0; q < n; ++q) {
    x[q] += wx * a[q];
    y[q] += wy * a[q];
  }
}

// (x y) += (from_x from_y) [b0 b1; b1 b2] over n entries, for non-overlapping arrays.
void add_block_product(double* __restrict x, double* __restrict y, const double* __restrict from_x,
                       const double* __restrict from_y, const Eigen::Vector3d& b, Eigen::Index n) {
  const double b0 = b(0), b1 = b(1), b2 = b(2);
  for (Eigen::Index i = 0; i < n; ++i) {
    x[i] += b0 * from_x[i] + b1 * from_y[i];
    y[i] += b1 * from_x[i] + b2 * from_y[i];
  }
}

// SD A (U x m) for the normalised SD, without forming SD A from SD (U N m multiply-adds, most of
// a tracking fit's texture time with the shipped model's 189 modes): SD_v A = J^T (M A), where M
// A (2L x m) costs 6 N m and J^T (M A) costs U 2L m; the normalisation then adds two rank-one
// terms, mean (1^T A) and along_t (t^T A). The same sum in another order: equal to rounding.
Eigen::MatrixXd steepest_descent_in_basis(
    const std::vector<std::array<int, 3>>& vertices, const std::vector<std::array<double, 3>>& weights,
    const Eigen::MatrixX2d& gradients,
    const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>& basis_rows,
    const Eigen::RowVectorXd& basis_column_sums, const Eigen::MatrixXd& jt, const NormalisationTerms& terms,
    const Eigen::VectorXd& t, double deviation) {
  const Eigen::Index modes = basis_rows.cols();
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> weighted_basis =
      Eigen::MatrixXd::Zero(jt.cols(), modes);  // M A
  // Plain loops over the rows' entries: Eigen's dynamic-size row expressions cost several times
  // their few multiply-adds here (six rows of `modes` entries per pixel).
  for (Eigen::Index j = 0; j < gradients.rows(); ++j) {
    const auto& v = vertices[static_cast<std::size_t>(j)];
    const auto& w = weights[static_cast<std::size_t>(j)];
    const double gx = gradients(j, 0), gy = gradients(j, 1);
    const double* a = basis_rows.data() + j * modes;
    for (int k = 0; k < 3; ++k) {
      double* row_x = weighted_basis.data() + 2 * v[k] * modes;
      add_scaled_pair(row_x, row_x + modes, a, w[k] * gx, w[k] * gy, modes);
    }
  }
  Eigen::MatrixXd sd_in_basis = jt * weighted_basis;
  sd_in_basis.noalias() -= terms.mean * basis_column_sums;
  sd_in_basis.noalias() -= terms.along_t * (t.transpose() * basis_rows);
  sd_in_basis /= deviation;
  return sd_in_basis;
}

// The pixel sums of the Hessian and the gradient through M (2L x N, pixel j's column its
// barycentric weights times its image derivative): M M^T's 2 x 2 blocks at the landmark pairs
// (each block is w_a w_b g g^T summed, symmetric: its xx, xy and yy), and M 1, M t and M r.
struct PixelSums {
  Eigen::Matrix<double, 3, Eigen::Dynamic> pair_blocks;
  Eigen::VectorXd ones, texture, residual;  // M 1, M t, M r
};
PixelSums pixel_sums(const std::vector<std::array<int, 3>>& vertices, const std::vector<std::array<double, 3>>& weights,
                     const std::vector<std::array<int, 6>>& pixel_pairs,
                     const std::vector<std::array<double, 6>>& pixel_pair_weights, std::size_t num_pairs,
                     const Eigen::MatrixX2d& gradients, const Eigen::VectorXd& t, const Eigen::VectorXd& r,
                     Eigen::Index coordinates) {
  PixelSums out{Eigen::Matrix<double, 3, Eigen::Dynamic>::Zero(3, static_cast<Eigen::Index>(num_pairs)),
                Eigen::VectorXd::Zero(coordinates), Eigen::VectorXd::Zero(coordinates),
                Eigen::VectorXd::Zero(coordinates)};
  for (Eigen::Index j = 0; j < gradients.rows(); ++j) {
    const std::size_t pixel = static_cast<std::size_t>(j);
    const double gx = gradients(j, 0), gy = gradients(j, 1);
    for (int k = 0; k < 3; ++k) {
      const Eigen::Index x = 2 * vertices[pixel][k];
      const double wx = weights[pixel][k] * gx, wy = weights[pixel][k] * gy;
      out.ones(x) += wx;
      out.ones(x + 1) += wy;
      out.texture(x) += t(j) * wx;
      out.texture(x + 1) += t(j) * wy;
      out.residual(x) += r(j) * wx;
      out.residual(x + 1) += r(j) * wy;
    }
    const Eigen::Vector3d outer(gx * gx, gx * gy, gy * gy);
    for (int p = 0; p < 6; ++p) out.pair_blocks.col(pixel_pairs[pixel][p]) += pixel_pair_weights[pixel][p] * outer;
  }
  return out;
}

// J^T (M M^T) (columns per landmark coordinate, like jt = J^T) from M M^T's pair blocks: block
// (a, b) adds to columns 2a, 2a + 1 from jt's columns 2b, 2b + 1 and, off the diagonal, back.
Eigen::MatrixXd jacobian_times_pair_blocks(const Eigen::MatrixXd& jt, const std::vector<std::array<int, 2>>& pairs,
                                           const Eigen::Matrix<double, 3, Eigen::Dynamic>& blocks) {
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(jt.rows(), jt.cols());
  const Eigen::Index rows = jt.rows();
  // Plain loops over the columns' entries (a few dozen each): Eigen's dynamic-size column
  // expressions cost several times their multiply-adds here.
  const auto add = [&](Eigen::Index to, Eigen::Index from, const Eigen::Vector3d& b) {
    double* to_x = out.data() + 2 * to * rows;
    const double* from_x = jt.data() + 2 * from * rows;
    add_block_product(to_x, to_x + rows, from_x, from_x + rows, b, rows);
  };
  for (std::size_t p = 0; p < pairs.size(); ++p) {
    const Eigen::Vector3d b = blocks.col(static_cast<Eigen::Index>(p));
    add(pairs[p][0], pairs[p][1], b);
    if (pairs[p][0] != pairs[p][1]) add(pairs[p][1], pairs[p][0], b);
  }
  return out;
}

}  // namespace

Eigen::MatrixXd TextureTerm::steepest_descent(const TextureImage& image, const Shape2D& shape,
                                              const Eigen::MatrixXd& shape_jacobian, Eigen::Index unknowns) const {
  double deviation = 0.0;
  Eigen::MatrixX2d gradients;
  const Eigen::VectorXd t = sample(image, shape, &deviation, &gradients);
  if (deviation <= 1e-6) return Eigen::MatrixXd::Zero(num_pixels(), unknowns);
  return steepest_descent_transposed(vertices_, weights_, t, deviation, gradients, shape_jacobian, unknowns)
      .transpose();
}

TextureLinearisation TextureTerm::linearise(const TextureImage& image, const Shape2D& shape,
                                            const Eigen::MatrixXd& shape_jacobian, Eigen::Index unknowns) const {
  if (shape_jacobian.rows() != 2 * num_landmarks_ || shape_jacobian.cols() < unknowns)
    throw Error("texture term: the shape Jacobian has the wrong size");
  TextureLinearisation out;
  double deviation = 0.0;
  Eigen::MatrixX2d gradients;
  const Eigen::VectorXd t = sample(image, shape, &deviation, &gradients);
  out.hessian = Eigen::MatrixXd::Zero(unknowns, unknowns);
  out.gradient = Eigen::VectorXd::Zero(unknowns);
  if (deviation <= 1e-6) return out;

  // Project out the appearance: r and SD lose their components in span(A) (eq. 14), so that
  // H = SD^T (I - A A^T) SD and g = SD^T (I - A A^T) r with A orthonormal.
  Eigen::VectorXd r = t - mean_;
  r.noalias() -= basis_ * (basis_.transpose() * r);
  out.cost = 0.5 * r.squaredNorm();
  // SD = J^T M P / sigma with P = I - 1 1^T / N - t t^T / N (the normalisation; a projection,
  // t having zero mean and norm^2 N), so SD SD^T = J^T (M M^T - c c^T / N - d d^T / N) J / sigma^2
  // with c = M 1 and d = M t: M M^T is sparse (2 x 2 blocks at the landmark pairs), and SD itself
  // (U x N) is never formed. The trace over all the Jacobian's columns is wanted; the Hessian and
  // the gradient for the first `unknowns` only.
  const Eigen::MatrixXd jt = shape_jacobian.transpose();
  const Eigen::Index count = t.size();
  const double n = static_cast<double>(count);
  const PixelSums sums = pixel_sums(vertices_, weights_, pixel_pairs_, pixel_pair_weights_, landmark_pairs_.size(),
                                    gradients, t, r, jt.cols());
  const Eigen::MatrixXd jt_blocks = jacobian_times_pair_blocks(jt, landmark_pairs_, sums.pair_blocks);  // J^T M M^T
  const NormalisationTerms terms{jt * sums.ones / n, jt * sums.texture / n};  // SD_v's mean, SD_v t / N
  const Eigen::MatrixXd sd_in_basis = steepest_descent_in_basis(vertices_, weights_, gradients, basis_rows_,
                                                                basis_column_sums_, jt, terms, t, deviation);  // U x m
  const double variance = deviation * deviation;
  Eigen::MatrixXd lower = Eigen::MatrixXd::Zero(unknowns, unknowns);
  lower.triangularView<Eigen::Lower>() = jt_blocks.topRows(unknowns) * jt.topRows(unknowns).transpose();
  lower.selfadjointView<Eigen::Lower>().rankUpdate(terms.mean.head(unknowns), -n);
  lower.selfadjointView<Eigen::Lower>().rankUpdate(terms.along_t.head(unknowns), -n);
  lower /= variance;
  lower.selfadjointView<Eigen::Lower>().rankUpdate(sd_in_basis.topRows(unknowns), -1.0);
  out.hessian = lower.selfadjointView<Eigen::Lower>();
  // SD r = J^T M P r / sigma, with M P r = M r - c (1^T r) / N - d (t^T r) / N (r is already
  // projected off the appearance, so SD^T P_A r = SD^T r here).
  out.gradient.noalias() =
      (jt.topRows(unknowns) * sums.residual - terms.mean.head(unknowns) * r.sum() - terms.along_t.head(unknowns) * t.dot(r)) /
      deviation;
  out.full_trace = (jt_blocks.cwiseProduct(jt).sum() - n * (terms.mean.squaredNorm() + terms.along_t.squaredNorm())) /
                       variance -
                   sd_in_basis.squaredNorm();
  out.valid = true;
  return out;
}

Eigen::VectorXd TextureTerm::residual(const TextureImage& image, const Shape2D& shape, double* deviation) const {
  return sample(image, shape, deviation) - mean_;
}

Shape2D TextureTerm::landmark_correction(const TextureImage& image, const Shape2D& shape, bool* valid) const {
  if (!regressor_) throw Error("texture term: no texture regressor");
  double deviation = 0.0;
  const Eigen::VectorXd r = residual(image, shape, &deviation);
  if (valid) *valid = deviation > 1e-6;
  if (deviation <= 1e-6) return Shape2D::Zero(num_landmarks_, 2);
  // The regressor was trained in the mean shape's frame; its corrections turn with the face.
  const Eigen::VectorXd flat = regressor_map_.transpose() * regressor_->features(r, shape) + regressor_bias_;
  const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>> correction(flat.data(),
                                                                                               num_landmarks_, 2);
  const SimilarityTransform pose = align_similarity(mean_shape_, shape);
  const Eigen::Matrix2d rotation_scale = (Eigen::Matrix2d() << pose.a, -pose.b, pose.b, pose.a).finished();
  return correction * rotation_scale.transpose();
}

TextureLinearisation TextureTerm::linearise_learned(const TextureImage& image, const Shape2D& shape,
                                                    const Eigen::MatrixXd& shape_jacobian,
                                                    Eigen::Index unknowns) const {
  if (shape_jacobian.rows() != 2 * num_landmarks_ || shape_jacobian.cols() < unknowns)
    throw Error("texture term: the shape Jacobian has the wrong size");
  TextureLinearisation out;
  out.hessian = Eigen::MatrixXd::Zero(unknowns, unknowns);
  out.gradient = Eigen::VectorXd::Zero(unknowns);
  bool valid = false;
  const Shape2D d = landmark_correction(image, shape, &valid);
  if (!valid) return out;
  Eigen::VectorXd flat(2 * num_landmarks_);
  for (int i = 0; i < num_landmarks_; ++i) flat.segment<2>(2 * i) = d.row(i).transpose();
  // Each coordinate weighted by the inverse of the variance the regressor left in training (in
  // model units; the frame's scale is common to all and K absorbs it).
  const Eigen::VectorXd& weight = target_weight_;
  const auto j = shape_jacobian.leftCols(unknowns);
  const Eigen::MatrixXd jt_w = j.transpose() * weight.asDiagonal();
  out.hessian.noalias() = jt_w * j;
  out.gradient.noalias() = -(jt_w * flat);
  out.full_trace = (shape_jacobian.array().square().colwise() * weight.array()).sum();
  out.cost = 0.5 * flat.dot(weight.cwiseProduct(flat));
  out.valid = true;
  return out;
}

}  // namespace facetrack::detail
