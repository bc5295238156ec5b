#pragma once
// A refinement of the fitted landmarks: an ensemble of regression trees (Kazemi and Sullivan,
// "One millisecond face alignment with an ensemble of regression trees", CVPR 2014), run once
// after the CLM fit on still images (and on every tracked frame when TrackerOptions::refinement
// asks; off by default, as it costs steadiness).
//
// The CLM places the face well (its pose) but each landmark only as well as its patch expert
// and the shape model allow; the cascade reads the pixels around the whole current shape at once
// and corrects every point. It works in a crop of the face normalised by the fit: the fitted
// shape's similarity to a reference shape (the shape model's mean placed in the crop) maps the
// crop into the image, so the cascade sees the face upright and at one scale whatever the photo.
// Each level of the cascade samples a few hundred pixels, each at an offset from its nearest
// landmark of the current shape (turned and scaled with it), and adds the leaves that the
// differences of pixel pairs select in each of its trees.
//
// Unlike dlib's shape_predictor, which always starts from its mean shape inside a box, the cascade
// starts from the fitted shape, and its trees are trained on the CLM's own fits of the training
// faces (landmark_refiner_training.hpp): the errors it learns to correct are the fit's. It is
// stored in the model file (section LREF, docs/model-format.md).

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "facetrack/core/geometry.hpp"

namespace facetrack {

class ModelFile;

// The pixel values a level reads from a crop for the normalised shape `current`: each feature
// pixel placed at its anchor of the current shape, its offset turned and scaled as the current
// shape is from the mean, rounded to the nearest pixel; 0 outside the crop (as dlib's
// extract_feature_pixel_values). Training and refining read them through this one function.
struct RefinerLevel;
void sample_refiner_pixels(const RefinerLevel& level, const cv::Mat& crop, const Eigen::VectorXf& current,
                           const Eigen::VectorXf& mean_shape, const Eigen::Vector2d& box_origin, double box_side,
                           std::vector<std::uint8_t>& values);

// One level of the cascade: its feature pixels and its trees (all of depth `tree_depth`).
struct RefinerLevel {
  // Per feature pixel: the landmark it hangs from and its offset from it in the normalised frame
  // of the mean shape (turned and scaled with the current shape when sampled).
  std::vector<int> anchor;
  Eigen::Matrix2Xf offset;  // 2 x features
  // Per tree, its 2^depth - 1 splits in breadth-first order (node i has children 2i + 1 and
  // 2i + 2): a split goes left when pixel[first] - pixel[second] > threshold.
  std::vector<int> split_first, split_second;  // trees x (2^depth - 1), tree by tree
  std::vector<float> split_threshold;
  // Per tree, its 2^depth leaves: the shape increments (2N, x0 y0 x1 y1 ... in the normalised
  // frame), one column per leaf, tree by tree.
  Eigen::MatrixXf leaves;  // 2N x (trees * 2^depth)
};

// Whether a fit is refined (when the model has a refiner).
struct RefinementOptions {
  bool enabled = true;
};

// The crop of a face: the image warped by the inverse of `crop_to_image` into crop_size x
// crop_size pixels (CV_8U; smoothed first where it shrinks the face by more than 2x).
cv::Mat warp_refiner_crop(const cv::Mat& gray, const SimilarityTransform& crop_to_image, int crop_size);

class LandmarkRefiner {
 public:
  LandmarkRefiner() = default;
  // `reference` (N x 2, crop pixels) defines the crop: a fit's similarity to it maps the crop
  // into the image. The normalised frame maps to crop pixels by (u, v) -> box_origin + box_side
  // (u, v). `mean_shape` is 2N (normalised). Throws Error when the parts do not fit together.
  LandmarkRefiner(int crop_size, Shape2D reference, Eigen::Vector2d box_origin, double box_side,
                  Eigen::VectorXf mean_shape, int tree_depth, std::vector<RefinerLevel> levels);

  bool empty() const { return levels_.empty(); }
  int num_points() const { return static_cast<int>(reference_.rows()); }
  int crop_size() const { return crop_size_; }
  int tree_depth() const { return tree_depth_; }
  int num_levels() const { return static_cast<int>(levels_.size()); }
  int num_trees() const;  // over all levels
  int features_per_level() const;
  const Eigen::VectorXf& mean_shape() const { return mean_shape_; }
  Eigen::Vector2d box_origin() const { return box_origin_; }
  double box_side() const { return box_side_; }
  const Shape2D& reference() const { return reference_; }
  const std::vector<RefinerLevel>& levels() const { return levels_; }

  // The landmarks moved by every level, from `fitted` (N x 2, image pixels, the fit's result).
  // `gray` is the 8-bit grey image. An empty refiner returns `fitted`.
  Shape2D refine(const cv::Mat& gray, const Shape2D& fitted) const;
  // The same from the crop (exposed for tests): `crop` is crop_size x crop_size, CV_8U, and
  // `start` the shape in crop pixels; returns crop pixels.
  Shape2D refine_in_crop(const cv::Mat& crop, const Shape2D& start) const;
  // The same in the normalised frame (2N, x0 y0 ...), from level `first_level` on.
  Eigen::VectorXf refine_normalised(const cv::Mat& crop, Eigen::VectorXf shape, int first_level = 0) const;
  // The crop for `fitted`: crop -> image similarity (the fit's similarity to the reference).
  SimilarityTransform crop_to_image(const Shape2D& fitted) const;

  static constexpr std::uint32_t kSectionVersion = 1;
  void write(ModelFile& file) const;                   // section "LREF"
  static LandmarkRefiner read(const ModelFile& file);  // throws Error if malformed or newer

 private:
  int crop_size_ = 0;
  Shape2D reference_;
  Eigen::Vector2d box_origin_ = Eigen::Vector2d::Zero();
  double box_side_ = 0.0;
  Eigen::VectorXf mean_shape_;
  int tree_depth_ = 0;
  std::vector<RefinerLevel> levels_;
};

}  // namespace facetrack
