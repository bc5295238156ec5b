#pragma once
// The AAM texture model of the paper's section 2.2 (eq. 7): A = A0 + sum c_i A_i, over the
// shape-normalised texture of the eye and lip regions only (the paper's Fig. 2d).
//
// A texture is sampled by warping the image from the fitted shape into the mean-shape frame,
// taking the pixels of the region mask, and normalising them to zero mean and unit variance
// (which removes brightness and contrast).

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "facetrack/core/section_tag.hpp"
#include "facetrack/models/piecewise_affine_warp.hpp"

namespace facetrack {

class ModelFile;
class ShapeModel;

class TextureModel {
 public:
  TextureModel() = default;
  // mask_pixels: indices into warp.pixels(); mean: one value per mask pixel; basis: P x m
  // orthonormal; eigenvalues: m.
  TextureModel(PiecewiseAffineWarp warp, std::vector<int> mask_pixels, Eigen::VectorXf mean, Eigen::MatrixXf basis,
               Eigen::VectorXf eigenvalues, double variance_fraction = 0.0, int training_images = 0);

  const PiecewiseAffineWarp& warp() const { return warp_; }
  const std::vector<int>& mask_pixels() const { return mask_pixels_; }
  int num_pixels() const { return static_cast<int>(mask_pixels_.size()); }
  int num_modes() const { return static_cast<int>(basis_.cols()); }
  const Eigen::VectorXf& mean() const { return mean_; }
  const Eigen::MatrixXf& basis() const { return basis_; }
  const Eigen::VectorXf& eigenvalues() const { return eigenvalues_; }
  double variance_fraction() const { return variance_fraction_; }
  int training_images() const { return training_images_; }
  bool empty() const { return mean_.size() == 0; }

  // The normalised masked texture of `image` (8-bit grey) under `shape` (image coordinates).
  Eigen::VectorXf sample(const cv::Mat& image, const Shape2D& shape) const;
  // A0 + A c.
  Eigen::VectorXf instance(const Eigen::VectorXf& params) const;
  // The parameters c = A^T (t - A0) of a normalised texture.
  Eigen::VectorXf project(const Eigen::VectorXf& texture) const;
  // A masked texture as a frame-sized CV_32F image (0 outside the mask), for pictures.
  cv::Mat to_frame_image(const Eigen::VectorXf& texture) const;
  // 255 on the mask pixels of the frame.
  cv::Mat mask_image() const;

  // The face model's texture; a texture regressor's own frame has the same layout under
  // TextureRegressor::kTextureFrameTag.
  static constexpr SectionTag kSectionTag = make_tag("TEXR");
  static constexpr std::uint32_t kSectionVersion = 1;
  void write(ModelFile& file, const SectionTag& tag = kSectionTag) const;
  // Throws Error if missing or malformed.
  static TextureModel read(const ModelFile& file, const SectionTag& tag = kSectionTag);

 private:
  PiecewiseAffineWarp warp_;
  std::vector<int> mask_pixels_;
  Eigen::VectorXf mean_;
  Eigen::MatrixXf basis_;
  Eigen::VectorXf eigenvalues_;
  double variance_fraction_ = 0.0;
  int training_images_ = 0;
};

// Zero mean, unit variance (a constant vector becomes all zeros).
void normalise_texture(Eigen::VectorXf& texture);

}  // namespace facetrack
