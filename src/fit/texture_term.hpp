#pragma once
// The AAM global texture term of the paper's section 2.2 (eqs. 9, 13, 14 and 16), private to
// facetrack_fit (exposed here for the tests).
//
//   Q_aam = 1/2 || A0 + A c - t(W(x; p, q)) ||^2  over the texture model's pixels x (the eyes
//   and lips, or the whole face: TextureModelTrainingOptions::region),
//
// with the appearance parameters c optimised out ("project out", eq. 14): the residual and the
// steepest-descent images are both projected off span(A), so Q_aam depends on (q, p) only.
//
// t is the sampled texture normalised to zero mean and unit variance, exactly as the texture
// model was trained. The linearisation goes through that normalisation (rather than ignoring
// it or normalising the image gradient by the sample's deviation only): with v the raw samples,
// mean mu and deviation sigma, dt = (dv - mean(dv) - t (t . dv) / N) / sigma. Ignoring the two
// correction terms would let the fit "explain" a brightness or contrast change by moving the
// shape; the exact derivative costs two extra passes over the pixels.

#include <Eigen/Core>
#include <array>
#include <opencv2/core.hpp>
#include <vector>

#include "facetrack/core/geometry.hpp"
#include "facetrack/models/texture_model.hpp"
#include "facetrack/models/texture_regressor.hpp"

namespace facetrack::detail {

// An image ready for the texture term: its grey levels and their derivatives, all CV_32F.
struct TextureImage {
  cv::Mat grey;
  cv::Mat dx;  // d grey / d x, per pixel
  cv::Mat dy;
};
// From an 8-bit (or float) grey image: central differences after a light 3x3 smoothing (the
// Sobel operator divided by 8), so that the derivative is per pixel and matches the bilinear
// samples' scale. `blur_sigma` > 0 first smooths the image with a Gaussian (pixels), which
// widens the texture term's basin at the price of detail.
TextureImage make_texture_image(const cv::Mat& image, double blur_sigma = 0.0);

// The texture term's Gauss-Newton quantities at the current shape.
struct TextureLinearisation {
  double cost = 0.0;         // Q_aam = 1/2 |r|^2, r projected off the appearance basis
  Eigen::MatrixXd hessian;   // SD^T SD (eq. 16), unknowns x unknowns
  Eigen::VectorXd gradient;  // SD^T r (eq. 13): d Q_aam / d theta
  // The Hessian's trace over all the Jacobian's columns, not only the `unknowns` solved for
  // (K of eq. 8 compares whole traces, at the rigid first step too).
  double full_trace = 0.0;
  bool valid = false;  // false when the sampled texture is flat (no information)
};

class TextureTerm {
 public:
  // `modes`: how many of the model's appearance modes to project out (0 or more than the model
  // has: all of them).
  // `regressor` (optional, over the model's pixels) and `mean_shape` (the shape model's, in
  // whose frame the regressor's corrections are) are needed by linearise_learned() only.
  explicit TextureTerm(const TextureModel& model, int modes = 0, const TextureRegressor* regressor = nullptr,
                       Shape2D mean_shape = {});

  int num_pixels() const { return static_cast<int>(vertices_.size()); }
  int num_modes() const { return static_cast<int>(basis_.cols()); }

  // This term with `mean` as A0 (num_pixels() values): the same pixels, warp data and modes.
  TextureTerm with_mean(Eigen::VectorXd mean) const;

  // The normalised texture t of `image` under `shape` (landmarks in the image's coordinates),
  // with the raw samples' deviation; `gradients` (optional) receives the image derivative at
  // every sample (N x 2).
  Eigen::VectorXd sample(const TextureImage& image, const Shape2D& shape, double* deviation = nullptr,
                         Eigen::MatrixX2d* gradients = nullptr) const;

  // Q_aam alone (for tests and diagnostics).
  double cost(const TextureImage& image, const Shape2D& shape) const;

  // The Gauss-Newton terms for the parameters theta whose landmark Jacobian is
  // `shape_jacobian` (2L x U, rows x0, y0, x1, y1, ...: d landmark / d theta); only the first
  // `unknowns` columns are used.
  TextureLinearisation linearise(const TextureImage& image, const Shape2D& shape, const Eigen::MatrixXd& shape_jacobian,
                                 Eigen::Index unknowns) const;

  // The learned texture term (TextureDescent::Learned): the regressor's landmark correction d at
  // `shape` (turned from the mean shape's frame into the image's by the shape's similarity
  // alignment) gives fixed targets x_i + d_i, each coordinate weighted by the inverse of the
  // variance W the regressor left in training: Q = 1/2 sum d^T W d, H = J^T W J and the
  // gradient -J^T W d. Needs the regressor.
  TextureLinearisation linearise_learned(const TextureImage& image, const Shape2D& shape,
                                         const Eigen::MatrixXd& shape_jacobian, Eigen::Index unknowns) const;

  // The regressor's correction at `shape`, in the image's coordinates (L x 2); zeros when the
  // sampled texture is flat (`valid`, optional, says which). Needs the regressor.
  Shape2D landmark_correction(const TextureImage& image, const Shape2D& shape, bool* valid = nullptr) const;

  // The residual t - A0 (not projected) that the regressor reads, and the raw samples' deviation.
  Eigen::VectorXd residual(const TextureImage& image, const Shape2D& shape, double* deviation = nullptr) const;

  // The steepest-descent images before projection, d t / d theta (N x unknowns), exposed for
  // the tests' comparison with numeric differences.
  Eigen::MatrixXd steepest_descent(const TextureImage& image, const Shape2D& shape,
                                   const Eigen::MatrixXd& shape_jacobian, Eigen::Index unknowns) const;

 private:
  void index_landmark_pairs();  // landmark_pairs_, pixel_pairs_ and pixel_pair_weights_

  // Per mask pixel, precomputed once: its triangle's three landmarks and their barycentric
  // weights, so that the warp W(x) = sum_k w_k s_k and its derivative d W / d s_k = w_k.
  std::vector<std::array<int, 3>> vertices_;
  std::vector<std::array<double, 3>> weights_;
  Eigen::VectorXd mean_;   // A0
  Eigen::MatrixXd basis_;  // A (N x m), orthonormal columns
  // A again, row-major (each pixel's row contiguous), and 1^T A: linearise() forms SD A through
  // the landmark Jacobian's factor rather than from SD itself (texture_term.cpp says why).
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> basis_rows_;
  Eigen::RowVectorXd basis_column_sums_;
  // The landmark pairs (a <= b) that share a triangle of some mask pixel, and per pixel the
  // pairs of its triangle's vertices (0-0, 1-1, 2-2, 0-1, 0-2, 1-2) with their weight products:
  // linearise() forms SD SD^T as J^T (M M^T) J, and M M^T has 2 x 2 blocks at these pairs only.
  std::vector<std::array<int, 2>> landmark_pairs_;
  std::vector<std::array<int, 6>> pixel_pairs_;
  std::vector<std::array<double, 6>> pixel_pair_weights_;
  int num_landmarks_ = 0;
  // The regressor's map, bias and target weights (inverse residual variances), converted once:
  // the fit reads them at every step.
  const TextureRegressor* regressor_ = nullptr;
  Eigen::MatrixXd regressor_map_;   // features x 2L
  Eigen::VectorXd regressor_bias_;  // 2L
  Eigen::VectorXd target_weight_;   // 2L
  Shape2D mean_shape_;
};

}  // namespace facetrack::detail
