#include "facetrack/models/texture_model.hpp"

#include <algorithm>
#include <cmath>

#include "facetrack/core/check.hpp"
#include "facetrack/core/error.hpp"
#include "facetrack/core/model_file.hpp"

namespace facetrack {

void normalise_texture(Eigen::VectorXf& texture) {
  if (texture.size() == 0) return;
  const float mean = texture.mean();
  texture.array() -= mean;
  const float sd = std::sqrt(texture.squaredNorm() / static_cast<float>(texture.size()));
  if (sd > 1e-6f)
    texture /= sd;
  else
    texture.setZero();
}

TextureModel::TextureModel(PiecewiseAffineWarp warp, std::vector<int> mask_pixels, Eigen::VectorXf mean,
                           Eigen::MatrixXf basis, Eigen::VectorXf eigenvalues, double variance_fraction,
                           int training_images)
    : warp_(std::move(warp)),
      mask_pixels_(std::move(mask_pixels)),
      mean_(std::move(mean)),
      basis_(std::move(basis)),
      eigenvalues_(std::move(eigenvalues)),
      variance_fraction_(variance_fraction),
      training_images_(training_images) {
  FACETRACK_CHECK(mean_.size() == 0 || mean_.size() == static_cast<Eigen::Index>(mask_pixels_.size()));
  FACETRACK_CHECK(basis_.cols() == eigenvalues_.size());
}

Eigen::VectorXf TextureModel::sample(const cv::Mat& image, const Shape2D& shape) const {
  Eigen::VectorXf texture = warp_.sample(image, shape, mask_pixels_);
  normalise_texture(texture);
  return texture;
}

Eigen::VectorXf TextureModel::instance(const Eigen::VectorXf& params) const {
  FACETRACK_CHECK(params.size() <= num_modes());
  Eigen::VectorXf t = mean_;
  if (params.size() > 0) t += basis_.leftCols(params.size()) * params;
  return t;
}

Eigen::VectorXf TextureModel::project(const Eigen::VectorXf& texture) const {
  FACETRACK_CHECK(texture.size() == mean_.size());
  return basis_.transpose() * (texture - mean_);
}

cv::Mat TextureModel::to_frame_image(const Eigen::VectorXf& texture) const {
  FACETRACK_CHECK(texture.size() == num_pixels());
  cv::Mat image = cv::Mat::zeros(warp_.frame_size(), CV_32F);
  for (int i = 0; i < num_pixels(); ++i) {
    const auto& px = warp_.pixels()[mask_pixels_[i]];
    image.at<float>(px.y, px.x) = texture(i);
  }
  return image;
}

cv::Mat TextureModel::mask_image() const {
  cv::Mat mask = cv::Mat::zeros(warp_.frame_size(), CV_8U);
  for (int index : mask_pixels_) {
    const auto& px = warp_.pixels()[index];
    mask.at<std::uint8_t>(px.y, px.x) = 255;
  }
  return mask;
}

void TextureModel::write(ModelFile& file, const SectionTag& tag) const {
  ByteWriter out;
  out.i32(warp_.frame_size().width);
  out.i32(warp_.frame_size().height);
  out.matrix_f64(warp_.reference());
  std::vector<int> flat;
  for (const auto& t : warp_.triangles()) flat.insert(flat.end(), t.begin(), t.end());
  out.vector_i32(flat);
  out.vector_i32(mask_pixels_);
  out.matrix_f32(mean_);
  out.matrix_f32(basis_);
  out.matrix_f32(eigenvalues_);
  out.f64(variance_fraction_);
  out.i32(training_images_);
  file.add(tag, kSectionVersion, out);
}

TextureModel TextureModel::read(const ModelFile& file, const SectionTag& tag) {
  ByteReader in = file.reader(tag, kSectionVersion);
  const int width = in.i32();
  const int height = in.i32();
  const Eigen::MatrixXd reference = in.matrix_f64();
  const std::vector<int> flat = in.vector_i32();
  std::vector<int> mask = in.vector_i32();
  Eigen::MatrixXf mean = in.matrix_f32();
  Eigen::MatrixXf basis = in.matrix_f32();
  Eigen::MatrixXf eigenvalues = in.matrix_f32();
  const double variance_fraction = in.f64();
  const int training_images = in.i32();
  in.expect_end();

  if (width <= 0 || height <= 0 || width > 4096 || height > 4096) in.fail("corrupt (bad frame size)");
  if (reference.cols() != 2 || reference.rows() < 3) in.fail("corrupt (bad reference shape)");
  const double side = std::max(width, height);
  if ((reference.array().abs() > 2 * side).any()) in.fail("corrupt (reference shape far outside its frame)");
  if (flat.size() % 3 != 0 || flat.empty()) in.fail("corrupt (bad triangle list)");
  std::vector<Triangle> triangles;
  for (std::size_t i = 0; i < flat.size(); i += 3) {
    for (int k = 0; k < 3; ++k)
      if (flat[i + k] < 0 || flat[i + k] >= reference.rows()) in.fail("corrupt (triangle vertex out of range)");
    triangles.push_back({flat[i], flat[i + 1], flat[i + 2]});
  }
  PiecewiseAffineWarp warp(reference, triangles, cv::Size(width, height));
  for (int index : mask)
    if (index < 0 || index >= static_cast<int>(warp.pixels().size())) in.fail("corrupt (mask pixel out of range)");
  if (mean.cols() != 1 || mean.rows() != static_cast<Eigen::Index>(mask.size()))
    in.fail("corrupt (mean texture size does not match the mask)");
  if (basis.rows() != mean.rows() || eigenvalues.cols() != 1 || eigenvalues.rows() != basis.cols())
    in.fail("corrupt (texture basis sizes do not match)");
  return TextureModel(std::move(warp), std::move(mask), mean.col(0), basis, eigenvalues.col(0), variance_fraction,
                      training_images);
}

}  // namespace facetrack
