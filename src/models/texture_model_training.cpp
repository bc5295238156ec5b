#include "facetrack/models/texture_model_training.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <opencv2/imgproc.hpp>

#include "facetrack/core/error.hpp"
#include "facetrack/core/landmarks.hpp"

namespace facetrack {

const char* to_string(TextureRegion region) {
  return enum_word(region);
}

void TextureModelTrainingOptions::validate() const {
  if (!(frame_inter_ocular >= 8.0 && frame_inter_ocular <= 400.0))
    throw Error("texture model: frame_inter_ocular must be in [8, 400] pixels");
  if (frame_border < 0) throw Error("texture model: frame_border must be >= 0");
  if (!(region_margin >= 0.0 && region_margin < 1.0)) throw Error("texture model: region_margin must be in [0, 1)");
  if (!(variance_fraction > 0.0 && variance_fraction <= 1.0))
    throw Error("texture model: variance_fraction must be in (0, 1]");
  if (max_modes < 0) throw Error("texture model: max_modes must be >= 0");
}

namespace {

// Frame pixels of the chosen regions: each region's landmarks' convex hull, grown by `margin`
// pixels (the frame holds only pixels inside the triangulated hull, so the face's growth past
// the jaw is clipped there).
cv::Mat region_mask(const Shape2D& reference, cv::Size size, double margin, TextureRegion which) {
  cv::Mat mask = cv::Mat::zeros(size, CV_8U);
  // Landmark index ranges [first, last): the eyes and the outer lips, or all 68 points.
  const std::vector<std::array<int, 2>> regions = which == TextureRegion::Face
                                                      ? std::vector<std::array<int, 2>>{{0, ibug68::kNumPoints}}
                                                      : std::vector<std::array<int, 2>>{{36, 42}, {42, 48}, {48, 60}};
  for (const auto& r : regions) {
    std::vector<cv::Point2f> points;
    for (int i = r[0]; i < r[1]; ++i)
      points.emplace_back(static_cast<float>(reference(i, 0)), static_cast<float>(reference(i, 1)));
    std::vector<cv::Point2f> hull;
    cv::convexHull(points, hull);
    cv::Mat region = cv::Mat::zeros(size, CV_8U);
    std::vector<cv::Point> polygon;
    for (const auto& p : hull) polygon.emplace_back(cvRound(p.x), cvRound(p.y));
    cv::fillConvexPoly(region, polygon, 255);
    const int grow = std::max(0, static_cast<int>(std::lround(margin)));
    if (grow > 0) {
      cv::dilate(region, region, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * grow + 1, 2 * grow + 1)));
    }
    mask |= region;
  }
  return mask;
}

}  // namespace

TextureModel make_texture_frame(const ShapeModel& shape_model, const TextureModelTrainingOptions& options) {
  options.validate();
  if (shape_model.num_points() != ibug68::kNumPoints) throw Error("texture model: needs a 68-point shape model");
  Shape2D reference = shape_model.mean_shape();
  reference *= options.frame_inter_ocular / ibug68::inter_ocular_distance(reference);
  const Eigen::RowVector2d lo = reference.colwise().minCoeff();
  reference.rowwise() -= lo;
  reference.array() += options.frame_border;
  const Eigen::RowVector2d hi = reference.colwise().maxCoeff();
  const cv::Size size(static_cast<int>(std::ceil(hi.x())) + options.frame_border + 1,
                      static_cast<int>(std::ceil(hi.y())) + options.frame_border + 1);

  PiecewiseAffineWarp warp(reference, delaunay_triangulation(reference), size);
  const cv::Mat regions =
      region_mask(reference, size, options.region_margin * options.frame_inter_ocular, options.region);
  std::vector<int> mask;
  for (int i = 0; i < static_cast<int>(warp.pixels().size()); ++i) {
    const auto& px = warp.pixels()[i];
    if (regions.at<std::uint8_t>(px.y, px.x)) mask.push_back(i);
  }
  return TextureModel(std::move(warp), std::move(mask), Eigen::VectorXf(), Eigen::MatrixXf(), Eigen::VectorXf());
}

TextureModel train_texture_model(const std::vector<LabelledImage>& images, const ShapeModel& shape_model,
                                 const TextureModelTrainingOptions& options,
                                 const std::function<void(int, int)>& progress) {
  const TextureModel frame = make_texture_frame(shape_model, options);
  const int copies = options.mirroring.enabled ? 2 : 1;
  const int samples = static_cast<int>(images.size()) * copies;
  if (images.empty()) throw Error("texture model: no training images");
  for (const auto& item : images)  // checked up front: nothing may throw inside the parallel loop
    if (item.image.empty()) throw Error("texture model: image not loaded for " + item.name);

  Eigen::MatrixXf textures(frame.num_pixels(), samples);
  int done = 0;
#pragma omp parallel for schedule(dynamic)
  for (int i = 0; i < static_cast<int>(images.size()); ++i) {
    const LabelledImage& item = images[i];
    textures.col(copies * i) = frame.sample(item.image, item.shape);
    if (options.mirroring.enabled) {
      const auto [flipped, flipped_shape] = mirror(item.image, item.shape, options.mirroring.label_x_offset);
      textures.col(copies * i + 1) = frame.sample(flipped, flipped_shape);
    }
#pragma omp critical
    {
      ++done;
      if (progress) progress(done, static_cast<int>(images.size()));
    }
  }

  const Eigen::VectorXf mean = textures.rowwise().mean();
  Eigen::MatrixXd centred = (textures.colwise() - mean).cast<double>();
  // PCA through whichever Gram matrix is smaller: pixels x pixels or samples x samples.
  Eigen::VectorXd values;
  Eigen::MatrixXd vectors;
  if (centred.rows() <= centred.cols()) {
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(centred * centred.transpose() / (samples - 1.0));
    values = eigen.eigenvalues().reverse();
    vectors = eigen.eigenvectors().rowwise().reverse();
  } else {
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(centred.transpose() * centred / (samples - 1.0));
    values = eigen.eigenvalues().reverse();
    vectors = centred * eigen.eigenvectors().rowwise().reverse();
    for (int j = 0; j < vectors.cols(); ++j) {
      const double n = vectors.col(j).norm();
      if (n > 0) vectors.col(j) /= n;
    }
  }
  const double total = values.cwiseMax(0.0).sum();
  int modes = 0;
  double kept = 0.0;
  while (modes < values.size() && values(modes) > 1e-9 * total && kept < options.variance_fraction * total) {
    kept += values(modes);
    ++modes;
  }
  if (options.max_modes > 0) modes = std::min(modes, options.max_modes);
  if (modes == 0) throw Error("texture model: the training textures do not vary");
  kept = values.head(modes).sum();

  PiecewiseAffineWarp warp = frame.warp();
  std::vector<int> mask = frame.mask_pixels();
  return TextureModel(std::move(warp), std::move(mask), mean, vectors.leftCols(modes).cast<float>(),
                      values.head(modes).cast<float>(), kept / total, static_cast<int>(images.size()));
}

}  // namespace facetrack
