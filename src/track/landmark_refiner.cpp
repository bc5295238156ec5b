#include "facetrack/track/landmark_refiner.hpp"

#include <algorithm>
#include <cmath>

#include "facetrack/core/check.hpp"
#include "facetrack/core/error.hpp"
#include "facetrack/core/model_file.hpp"
#include "facetrack/patches/reference_frame.hpp"

namespace facetrack {

namespace {
const SectionTag kRefinerTag = make_tag("LREF");
constexpr int kMaxTreeDepth = 8;
constexpr int kMaxLevels = 50;
constexpr int kMaxFeatures = 65536;

int splits_per_tree(int depth) {
  return (1 << depth) - 1;
}
int leaves_per_tree(int depth) {
  return 1 << depth;
}

// The similarity part (scale and rotation, no translation) that takes `from` onto `to`, both 2N
// vectors: the matrix dlib's predictor turns the feature offsets by (find_tform_between_shapes).
Eigen::Matrix2f shape_rotation(const Eigen::VectorXf& from, const Eigen::VectorXf& to) {
  const int n = static_cast<int>(from.size() / 2);
  Shape2D a(n, 2), b(n, 2);
  for (int i = 0; i < n; ++i) {
    a.row(i) << from(2 * i), from(2 * i + 1);
    b.row(i) << to(2 * i), to(2 * i + 1);
  }
  const SimilarityTransform t = align_similarity(a, b);
  Eigen::Matrix2f m;
  m << static_cast<float>(t.a), static_cast<float>(-t.b), static_cast<float>(t.b), static_cast<float>(t.a);
  return m;
}

}  // namespace

void sample_refiner_pixels(const RefinerLevel& level, const cv::Mat& crop, const Eigen::VectorXf& current,
                           const Eigen::VectorXf& mean_shape, const Eigen::Vector2d& origin, double side,
                           std::vector<std::uint8_t>& values) {
  const Eigen::Matrix2f rotation = shape_rotation(mean_shape, current);
  const int count = static_cast<int>(level.anchor.size());
  values.resize(count);
  for (int i = 0; i < count; ++i) {
    const int a = level.anchor[i];
    const Eigen::Vector2f p = rotation * level.offset.col(i) + Eigen::Vector2f(current(2 * a), current(2 * a + 1));
    const long x = static_cast<long>(std::floor(origin.x() + side * p.x() + 0.5));
    const long y = static_cast<long>(std::floor(origin.y() + side * p.y() + 0.5));
    values[i] = (x >= 0 && y >= 0 && x < crop.cols && y < crop.rows) ? crop.at<std::uint8_t>(y, x) : 0;
  }
}

LandmarkRefiner::LandmarkRefiner(int crop_size, Shape2D reference, Eigen::Vector2d box_origin, double box_side,
                                 Eigen::VectorXf mean_shape, int tree_depth, std::vector<RefinerLevel> levels)
    : crop_size_(crop_size),
      reference_(std::move(reference)),
      box_origin_(box_origin),
      box_side_(box_side),
      mean_shape_(std::move(mean_shape)),
      tree_depth_(tree_depth),
      levels_(std::move(levels)) {
  const long n = reference_.rows();
  if (crop_size_ < 16 || crop_size_ > 1024) throw Error("landmark refiner: the crop size must be in [16, 1024]");
  if (n < 2 || mean_shape_.size() != 2 * n) throw Error("landmark refiner: the mean shape and the reference disagree");
  if (!(box_side_ > 0.0)) throw Error("landmark refiner: the box side must be positive");
  if (tree_depth_ < 1 || tree_depth_ > kMaxTreeDepth) throw Error("landmark refiner: the tree depth must be in [1, 8]");
  for (const RefinerLevel& level : levels_) {
    const int features = static_cast<int>(level.anchor.size());
    if (features < 2 || level.offset.cols() != features)
      throw Error("landmark refiner: a level's feature pixels do not match their anchors");
    for (int a : level.anchor)
      if (a < 0 || a >= n) throw Error("landmark refiner: a feature pixel's anchor is not a landmark");
    const std::size_t trees = level.split_threshold.size() / splits_per_tree(tree_depth_);
    if (trees < 1 || level.split_threshold.size() != trees * splits_per_tree(tree_depth_) ||
        level.split_first.size() != level.split_threshold.size() ||
        level.split_second.size() != level.split_threshold.size())
      throw Error("landmark refiner: a level's splits do not make whole trees");
    for (std::size_t i = 0; i < level.split_first.size(); ++i)
      if (level.split_first[i] < 0 || level.split_first[i] >= features || level.split_second[i] < 0 ||
          level.split_second[i] >= features)
        throw Error("landmark refiner: a split reads a feature pixel the level does not have");
    if (level.leaves.rows() != 2 * n || level.leaves.cols() != static_cast<long>(trees) * leaves_per_tree(tree_depth_))
      throw Error("landmark refiner: a level's leaves do not match its trees and the landmarks");
  }
}

int LandmarkRefiner::num_trees() const {
  int trees = 0;
  for (const RefinerLevel& level : levels_)
    trees += static_cast<int>(level.split_threshold.size()) / splits_per_tree(tree_depth_);
  return trees;
}

int LandmarkRefiner::features_per_level() const {
  return levels_.empty() ? 0 : static_cast<int>(levels_.front().anchor.size());
}

SimilarityTransform LandmarkRefiner::crop_to_image(const Shape2D& fitted) const {
  FACETRACK_CHECK(fitted.rows() == reference_.rows());
  return align_similarity(reference_, fitted);
}

cv::Mat warp_refiner_crop(const cv::Mat& gray, const SimilarityTransform& crop_to_image, int crop_size) {
  ReferenceFrame frame;
  frame.size = cv::Size(crop_size, crop_size);
  return frame.warp(gray, crop_to_image.inverse());
}

Shape2D LandmarkRefiner::refine(const cv::Mat& gray, const Shape2D& fitted) const {
  if (empty()) return fitted;
  const SimilarityTransform to_image = crop_to_image(fitted);
  const cv::Mat crop = warp_refiner_crop(gray, to_image, crop_size_);
  return to_image.apply(refine_in_crop(crop, to_image.inverse().apply(fitted)));
}

Shape2D LandmarkRefiner::refine_in_crop(const cv::Mat& crop, const Shape2D& start) const {
  FACETRACK_CHECK(start.rows() == reference_.rows());
  const long n = reference_.rows();
  Eigen::VectorXf current(2 * n);
  for (long i = 0; i < n; ++i) {
    current(2 * i) = static_cast<float>((start(i, 0) - box_origin_.x()) / box_side_);
    current(2 * i + 1) = static_cast<float>((start(i, 1) - box_origin_.y()) / box_side_);
  }
  current = refine_normalised(crop, std::move(current));
  Shape2D out(n, 2);
  for (long i = 0; i < n; ++i) {
    out(i, 0) = box_origin_.x() + box_side_ * current(2 * i);
    out(i, 1) = box_origin_.y() + box_side_ * current(2 * i + 1);
  }
  return out;
}

Eigen::VectorXf LandmarkRefiner::refine_normalised(const cv::Mat& crop, Eigen::VectorXf current,
                                                   int first_level) const {
  FACETRACK_CHECK(crop.type() == CV_8U && crop.rows == crop_size_ && crop.cols == crop_size_);
  FACETRACK_CHECK(current.size() == mean_shape_.size());
  const int splits = splits_per_tree(tree_depth_), leaves = leaves_per_tree(tree_depth_);
  std::vector<std::uint8_t> values;
  for (int l = first_level; l < num_levels(); ++l) {
    const RefinerLevel& level = levels_[l];
    sample_refiner_pixels(level, crop, current, mean_shape_, box_origin_, box_side_, values);
    const int trees = static_cast<int>(level.split_threshold.size()) / splits;
    for (int t = 0; t < trees; ++t) {
      const int base = t * splits;
      int node = 0;
      while (node < splits) {
        const int s = base + node;
        const float difference = static_cast<float>(values[level.split_first[s]]) - values[level.split_second[s]];
        node = difference > level.split_threshold[s] ? 2 * node + 1 : 2 * node + 2;
      }
      current += level.leaves.col(static_cast<long>(t) * leaves + (node - splits));
    }
  }
  return current;
}

void LandmarkRefiner::write(ModelFile& file) const {
  ByteWriter out;
  out.i32(crop_size_);
  out.matrix_f64(reference_);
  out.f64(box_origin_.x());
  out.f64(box_origin_.y());
  out.f64(box_side_);
  out.matrix_f32(mean_shape_);
  out.i32(tree_depth_);
  out.u32(static_cast<std::uint32_t>(levels_.size()));
  for (const RefinerLevel& level : levels_) {
    out.vector_i32(level.anchor);
    out.matrix_f32(level.offset);
    out.vector_i32(level.split_first);
    out.vector_i32(level.split_second);
    out.matrix_f32(Eigen::Map<const Eigen::VectorXf>(level.split_threshold.data(),
                                                     static_cast<long>(level.split_threshold.size())));
    out.matrix_f32(level.leaves);
  }
  file.add(kRefinerTag, kSectionVersion, out);
}

LandmarkRefiner LandmarkRefiner::read(const ModelFile& file) {
  ByteReader in = file.reader(kRefinerTag, kSectionVersion);
  const int crop_size = in.i32();
  if (crop_size < 16 || crop_size > 1024) in.fail("corrupt (bad crop size)");
  const Eigen::MatrixXd reference = in.matrix_f64();
  if (reference.cols() != 2 || reference.rows() < 2 || !reference.allFinite()) in.fail("corrupt (bad reference shape)");
  Eigen::Vector2d origin;
  origin.x() = in.f64();
  origin.y() = in.f64();
  const double side = in.f64();
  if (!origin.allFinite() || !(side > 0.0 && side < 1e6)) in.fail("corrupt (bad box)");
  const Eigen::MatrixXf mean = in.matrix_f32();
  if (mean.cols() != 1 || mean.rows() != 2 * reference.rows() || !mean.allFinite()) in.fail("corrupt (bad mean shape)");
  const int depth = in.i32();
  if (depth < 1 || depth > kMaxTreeDepth) in.fail("corrupt (bad tree depth)");
  const std::uint32_t count = in.u32();
  if (count < 1 || count > kMaxLevels) in.fail("corrupt (bad level count)");
  std::vector<RefinerLevel> levels(count);
  for (RefinerLevel& level : levels) {
    level.anchor = in.vector_i32();
    if (level.anchor.size() < 2 || level.anchor.size() > kMaxFeatures) in.fail("corrupt (bad feature count)");
    const Eigen::MatrixXf offset = in.matrix_f32();
    if (offset.rows() != 2 || offset.cols() != static_cast<long>(level.anchor.size()) || !offset.allFinite())
      in.fail("corrupt (bad feature offsets)");
    level.offset = offset;
    level.split_first = in.vector_i32();
    level.split_second = in.vector_i32();
    const Eigen::MatrixXf threshold = in.matrix_f32();
    if (threshold.cols() != 1 || !threshold.allFinite()) in.fail("corrupt (bad split thresholds)");
    level.split_threshold.assign(threshold.data(), threshold.data() + threshold.size());
    level.leaves = in.matrix_f32();
    if (!level.leaves.allFinite()) in.fail("corrupt (non-finite leaves)");
  }
  in.expect_end();
  Shape2D reference_shape = reference;
  try {
    return LandmarkRefiner(crop_size, std::move(reference_shape), origin, side, mean, depth, std::move(levels));
  } catch (const Error& e) {
    in.fail(std::string("corrupt (") + e.what() + ")");
  }
}

}  // namespace facetrack
