#include "facetrack/track/landmark_refiner_training.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cctype>
#include <cmath>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "facetrack/core/check.hpp"
#include "facetrack/core/error.hpp"
#include "facetrack/core/evaluation.hpp"
#include "facetrack/core/landmarks.hpp"
#include "facetrack/fit/fine_texture_step.hpp"
#include "facetrack/track/face_model.hpp"

namespace facetrack {

namespace {
constexpr double kPi = 3.14159265358979323846;

// Gamma, contrast and brightness through one lookup table.
void adjust_tone(cv::Mat& crop, std::mt19937_64& rng, double max_gamma) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double gamma = std::exp((2.0 * unit(rng) - 1.0) * std::log(max_gamma));
  const double contrast = 0.7 + 0.6 * unit(rng), brightness = 50.0 * unit(rng) - 25.0;
  cv::Mat table(1, 256, CV_8U);
  for (int v = 0; v < 256; ++v) {
    const double toned = 255.0 * std::pow(v / 255.0, gamma);
    table.at<std::uint8_t>(v) = cv::saturate_cast<std::uint8_t>(128.0 + contrast * (toned - 128.0) + brightness);
  }
  cv::LUT(crop, table, crop);
}

void add_noise(cv::Mat& crop, std::mt19937_64& rng, double max_sd) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  cv::Mat noise(crop.size(), CV_32F);
  cv::RNG cv_rng(rng());
  cv_rng.fill(noise, cv::RNG::NORMAL, 0.0, 2.0 + (max_sd - 2.0) * unit(rng));
  cv::Mat sum;
  crop.convertTo(sum, CV_32F);
  sum += noise;
  sum.convertTo(crop, CV_8U);
}

void compress_jpeg(cv::Mat& crop, std::mt19937_64& rng) {
  std::vector<std::uint8_t> bytes;
  const int quality = std::uniform_int_distribution<int>(30, 90)(rng);
  cv::imencode(".jpg", crop, bytes, {cv::IMWRITE_JPEG_QUALITY, quality});
  crop = cv::imdecode(bytes, cv::IMREAD_GRAYSCALE);
}

// A block over part of the jaw or the mouth (68 points only): flat grey or noise, a hand, a
// scarf or a microphone as far as the trees can tell. The truth stays where it is.
void occlude(cv::Mat& crop, const Shape2D& truth, std::mt19937_64& rng) {
  if (truth.rows() != ibug68::kNumPoints) return;
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const bool jaw = unit(rng) < 0.5;
  // The jaw: a run of consecutive contour points; the mouth: all of its points.
  int first = 48, last = 67;
  if (jaw) {
    first = std::uniform_int_distribution<int>(0, 12)(rng);
    last = first + std::uniform_int_distribution<int>(3, 6)(rng);
  }
  const Shape2D part = truth.middleRows(first, last - first + 1);
  const Eigen::RowVector2d lo = part.colwise().minCoeff(), hi = part.colwise().maxCoeff();
  const double grow = 0.15 * ibug68::inter_ocular_distance(truth);
  cv::Rect block(cv::Point(static_cast<int>(lo.x() - grow * unit(rng)), static_cast<int>(lo.y() - grow * unit(rng))),
                 cv::Point(static_cast<int>(hi.x() + grow * unit(rng)), static_cast<int>(hi.y() + grow * unit(rng))));
  block &= cv::Rect(0, 0, crop.cols, crop.rows);
  if (block.area() == 0) return;
  cv::Mat region = crop(block);
  if (unit(rng) < 0.5)
    region.setTo(cv::Scalar(std::uniform_int_distribution<int>(0, 255)(rng)));
  else
    cv::RNG(rng()).fill(region, cv::RNG::UNIFORM, 0, 256);
}

void augment(cv::Mat& crop, const Shape2D& truth, const RefinerAugmentationOptions& o, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  if (unit(rng) < o.photometric_probability) adjust_tone(crop, rng, o.max_gamma);
  if (unit(rng) < o.blur_probability) {
    const double sigma = 0.5 + (o.max_blur_sigma - 0.5) * unit(rng);
    cv::GaussianBlur(crop, crop, cv::Size(0, 0), sigma);
  }
  if (unit(rng) < o.noise_probability) add_noise(crop, rng, o.max_noise_sd);
  if (unit(rng) < o.jpeg_probability) compress_jpeg(crop, rng);
  if (unit(rng) < o.occluder_probability) occlude(crop, truth, rng);
}

// A start near the truth: its projection on the shape model with every parameter and the pose
// moved at random (the texture regressor's training starts).
ShapeParameters perturbed_start(const ShapeModel& shape_model, const Shape2D& truth,
                                const LandmarkRefinerTrainingOptions& o, std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  ShapeParameters start = shape_model.project(truth);
  for (Eigen::Index m = 0; m < start.params.size(); ++m)
    start.params(m) += o.shape_sd * std::sqrt(shape_model.eigenvalues()(m)) * normal(rng);
  const Eigen::Vector2d centre = truth.colwise().mean().transpose();
  const SimilarityTransform turn = SimilarityTransform::from_scale_rotation(
      std::exp(o.scale_sd * normal(rng)), o.rotation_sd_degrees * kPi / 180.0 * normal(rng), 0.0, 0.0);
  start.pose = SimilarityTransform{1.0, 0.0, centre.x(), centre.y()} * turn *
               SimilarityTransform{1.0, 0.0, -centre.x(), -centre.y()} * start.pose;
  const double inter_ocular = truth.rows() == ibug68::kNumPoints
                                  ? ibug68::inter_ocular_distance(truth)
                                  : 0.4 * (truth.colwise().maxCoeff() - truth.colwise().minCoeff()).maxCoeff();
  start.pose.tx += o.translation_sd * inter_ocular * normal(rng);
  start.pose.ty += o.translation_sd * inter_ocular * normal(rng);
  return start;
}

// The training set in the normalised frame: per fit its crop, its start and truth (2N columns)
// and its crop's similarity (for the summary).
struct TrainingSamples {
  std::vector<cv::Mat> crops;
  Eigen::MatrixXf truth, current;
  std::vector<SimilarityTransform> crop_to_image;
  std::vector<const Shape2D*> image_truth;
};

Eigen::VectorXf normalised(const Shape2D& crop_points, const Eigen::Vector2d& origin, double side) {
  Eigen::VectorXf v(crop_points.size());
  for (Eigen::Index i = 0; i < crop_points.rows(); ++i) {
    v(2 * i) = static_cast<float>((crop_points(i, 0) - origin.x()) / side);
    v(2 * i + 1) = static_cast<float>((crop_points(i, 1) - origin.y()) / side);
  }
  return v;
}

Shape2D unnormalised(const Eigen::VectorXf& v, const Eigen::Vector2d& origin, double side) {
  Shape2D s(v.size() / 2, 2);
  for (Eigen::Index i = 0; i < s.rows(); ++i) {
    s(i, 0) = origin.x() + side * v(2 * i);
    s(i, 1) = origin.y() + side * v(2 * i + 1);
  }
  return s;
}

// A copy of a fit moved by a small random similarity about its centre (scale sd 3%, rotation
// sd 2 degrees, translation sd 3% of the shape's size): another start near the same fit.
Shape2D jittered_fit(const Shape2D& fit, std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  const Eigen::RowVector2d centre = fit.colwise().mean();
  const double size = (fit.colwise().maxCoeff() - fit.colwise().minCoeff()).maxCoeff();
  const SimilarityTransform move =
      SimilarityTransform{1.0, 0.0, centre.x(), centre.y()} *
      SimilarityTransform::from_scale_rotation(std::exp(0.03 * normal(rng)), 2.0 * kPi / 180.0 * normal(rng),
                                               0.03 * size * normal(rng), 0.03 * size * normal(rng)) *
      SimilarityTransform{1.0, 0.0, -centre.x(), -centre.y()};
  return move.apply(fit);
}

TrainingSamples make_samples(const std::vector<RefinerTrainingFace>& faces, const Shape2D& reference,
                             const Eigen::Vector2d& origin, double side, const LandmarkRefinerTrainingOptions& o) {
  std::vector<std::array<int, 3>> fits;  // (face, fit, copy)
  for (int f = 0; f < static_cast<int>(faces.size()); ++f)
    for (int k = 0; k < static_cast<int>(faces[f].fits.size()); ++k)
      for (int c = 0; c < o.copies_per_fit; ++c) fits.push_back({f, k, c});
  const long count = static_cast<long>(fits.size()), n2 = reference.size();
  TrainingSamples samples;
  samples.crops.resize(count);
  samples.truth.resize(n2, count);
  samples.current.resize(n2, count);
  samples.crop_to_image.resize(count);
  samples.image_truth.resize(count);
#pragma omp parallel for schedule(dynamic, 16)
  for (long i = 0; i < count; ++i) {
    const RefinerTrainingFace& face = faces[fits[i][0]];
    std::mt19937_64 rng(o.seed * 1000003u + static_cast<std::uint64_t>(i));
    const Shape2D fit = fits[i][2] == 0 ? face.fits[fits[i][1]] : jittered_fit(face.fits[fits[i][1]], rng);
    const SimilarityTransform to_image = align_similarity(reference, fit);
    const SimilarityTransform to_crop = to_image.inverse();
    const Shape2D truth = to_crop.apply(face.truth);
    samples.crops[i] = refiner_training_crop(face.image, to_image, truth, o, rng());
    samples.truth.col(i) = normalised(truth, origin, side);
    samples.current.col(i) = normalised(to_crop.apply(fit), origin, side);
    samples.crop_to_image[i] = to_image;
    samples.image_truth[i] = &face.truth;
  }
  return samples;
}

// A level's pool of feature pixels: uniform in the mean shape's box grown by the padding, each
// hung from its nearest landmark of the mean.
void sample_pixel_pool(RefinerLevel& level, const Eigen::VectorXf& mean, const LandmarkRefinerTrainingOptions& o,
                       std::mt19937_64& rng) {
  const long n = mean.size() / 2;
  Eigen::Vector2f lo(1e9f, 1e9f), hi(-1e9f, -1e9f);
  for (long i = 0; i < n; ++i) {
    lo = lo.cwiseMin(Eigen::Vector2f(mean(2 * i), mean(2 * i + 1)));
    hi = hi.cwiseMax(Eigen::Vector2f(mean(2 * i), mean(2 * i + 1)));
  }
  const Eigen::Vector2f grow = static_cast<float>(o.feature_pool_region_padding) * (hi - lo);
  lo -= grow;
  hi += grow;
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  level.anchor.resize(o.feature_pool_size);
  level.offset.resize(2, o.feature_pool_size);
  for (int k = 0; k < o.feature_pool_size; ++k) {
    const Eigen::Vector2f p(lo.x() + (hi.x() - lo.x()) * unit(rng), lo.y() + (hi.y() - lo.y()) * unit(rng));
    long best = 0;
    float best_distance = std::numeric_limits<float>::infinity();
    for (long i = 0; i < n; ++i) {
      const float d = (p - Eigen::Vector2f(mean(2 * i), mean(2 * i + 1))).squaredNorm();
      if (d < best_distance) {
        best_distance = d;
        best = i;
      }
    }
    level.anchor[k] = static_cast<int>(best);
    level.offset.col(k) = p - Eigen::Vector2f(mean(2 * best), mean(2 * best + 1));
  }
}

struct Split {
  int first = 0, second = 1;
  float threshold = 0.0f;
};

// A random split: a pair of pool pixels, close ones preferred (probability exp(-d / lambda)), and a
// threshold in [-64, 64] grey levels (dlib's randomly_generate_split_feature).
Split random_split(const std::vector<Eigen::Vector2f>& pool, double lambda, std::mt19937_64& rng) {
  const int size = static_cast<int>(pool.size());
  std::uniform_int_distribution<int> pick(0, size - 1);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Split split;
  for (long tries = 0; tries < static_cast<long>(size) * size; ++tries) {
    split.first = pick(rng);
    do split.second = pick(rng);
    while (split.second == split.first);
    if (std::exp(-(pool[split.first] - pool[split.second]).norm() / lambda) > unit(rng)) break;
  }
  split.threshold = static_cast<float>((unit(rng) * 256.0 - 128.0) / 2.0);
  return split;
}

using FeatureMatrix = Eigen::Matrix<std::uint8_t, Eigen::Dynamic, Eigen::Dynamic>;  // pool x samples

bool goes_left(const Split& split, const std::uint8_t* values) {
  return static_cast<float>(values[split.first]) - static_cast<float>(values[split.second]) > split.threshold;
}

// One tree's growth over the samples' residuals: breadth-first, the best of the random splits at
// each node, the leaves the shrunk mean residual of their samples.
class TreeGrower {
 public:
  TreeGrower(const FeatureMatrix& features, const Eigen::MatrixXf& residual, const std::vector<Eigen::Vector2f>& pool,
             const LandmarkRefinerTrainingOptions& o)
      : features_(features), residual_(residual), pool_(pool), o_(o) {}

  // Appends the tree's splits to `level` and returns its leaves (2N x 2^depth); `leaf_of[s]` is
  // the leaf each sample reached.
  Eigen::MatrixXf grow(RefinerLevel& level, std::mt19937_64& rng, std::vector<int>& leaf_of) const {
    const long count = residual_.cols();
    std::vector<long> order(count);
    for (long s = 0; s < count; ++s) order[s] = s;
    const int splits = (1 << o_.tree_depth) - 1;
    std::vector<std::pair<long, long>> range(2 * splits + 1);
    std::vector<Eigen::VectorXf> sum(2 * splits + 1);
    range[0] = {0, count};
    sum[0] = residual_.rowwise().sum();
    for (int node = 0; node < splits; ++node) {
      const auto [begin, end] = range[node];
      std::vector<Split> candidates(o_.test_splits);
      for (Split& c : candidates) c = random_split(pool_, o_.lambda, rng);
      // Not a structured binding: C++17 lambdas cannot capture one (clang refuses).
      const std::pair<Split, Eigen::VectorXf> chosen = best_split(candidates, order, begin, end, sum[node]);
      const Split& best = chosen.first;
      const Eigen::VectorXf& left_sum = chosen.second;
      level.split_first.push_back(best.first);
      level.split_second.push_back(best.second);
      level.split_threshold.push_back(best.threshold);
      const auto middle = std::stable_partition(order.begin() + begin, order.begin() + end,
                                                [&](long s) { return goes_left(best, features_.col(s).data()); });
      const long mid = middle - order.begin();
      range[2 * node + 1] = {begin, mid};
      range[2 * node + 2] = {mid, end};
      sum[2 * node + 1] = left_sum;
      sum[2 * node + 2] = sum[node] - left_sum;
    }
    Eigen::MatrixXf leaves(residual_.rows(), splits + 1);
    leaf_of.assign(count, 0);
    for (int leaf = 0; leaf <= splits; ++leaf) {
      const auto [begin, end] = range[splits + leaf];
      leaves.col(leaf) = end > begin ? Eigen::VectorXf(sum[splits + leaf] * static_cast<float>(o_.nu / (end - begin)))
                                     : Eigen::VectorXf::Zero(residual_.rows());
      for (long k = begin; k < end; ++k) leaf_of[order[k]] = leaf;
    }
    return leaves;
  }

 private:
  // The candidate with the best score |L|^2 / l + |R|^2 / r, and its left sum. The sums are taken
  // over fixed chunks of the node's samples and added in chunk order, so that the result does
  // not depend on the number of threads.
  std::pair<Split, Eigen::VectorXf> best_split(const std::vector<Split>& candidates, const std::vector<long>& order,
                                               long begin, long end, const Eigen::VectorXf& total) const {
    const int c_count = static_cast<int>(candidates.size());
    const long size = end - begin;
    const int chunks = static_cast<int>(std::clamp<long>(size / 512, 1, 32));
    std::vector<Eigen::MatrixXf> left(chunks, Eigen::MatrixXf::Zero(residual_.rows(), c_count));
    std::vector<std::vector<long>> left_count(chunks, std::vector<long>(c_count, 0));
#pragma omp parallel for schedule(static) if (chunks > 1)
    for (int chunk = 0; chunk < chunks; ++chunk) {
      const long from = begin + size * chunk / chunks, to = begin + size * (chunk + 1) / chunks;
      for (long k = from; k < to; ++k) {
        const long s = order[k];
        const std::uint8_t* values = features_.col(s).data();
        for (int c = 0; c < c_count; ++c)
          if (goes_left(candidates[c], values)) {
            left[chunk].col(c) += residual_.col(s);
            ++left_count[chunk][c];
          }
      }
    }
    for (int chunk = 1; chunk < chunks; ++chunk) {
      left[0] += left[chunk];
      for (int c = 0; c < c_count; ++c) left_count[0][c] += left_count[chunk][c];
    }
    int best = 0;
    double best_score = -1.0;
    for (int c = 0; c < c_count; ++c) {
      const long l = left_count[0][c], r = size - l;
      const Eigen::VectorXf right = total - left[0].col(c);
      const double score = (l > 0 ? left[0].col(c).squaredNorm() / l : 0.0) + (r > 0 ? right.squaredNorm() / r : 0.0);
      if (score > best_score) {
        best_score = score;
        best = c;
      }
    }
    return {candidates[best], left[0].col(best)};
  }

  const FeatureMatrix& features_;
  const Eigen::MatrixXf& residual_;
  const std::vector<Eigen::Vector2f>& pool_;
  const LandmarkRefinerTrainingOptions& o_;
};

// One level: its pool, every sample's pixels at its current shape, then the trees, each grown on
// the residuals the trees before it left (the pixels stay those of the level's start).
RefinerLevel train_level(TrainingSamples& samples, const Eigen::VectorXf& mean, const Eigen::Vector2d& origin,
                         double side, const LandmarkRefinerTrainingOptions& o, std::mt19937_64& rng) {
  RefinerLevel level;
  sample_pixel_pool(level, mean, o, rng);
  std::vector<Eigen::Vector2f> pool(o.feature_pool_size);
  for (int k = 0; k < o.feature_pool_size; ++k)
    pool[k] = level.offset.col(k) + Eigen::Vector2f(mean(2 * level.anchor[k]), mean(2 * level.anchor[k] + 1));
  const long count = samples.current.cols();
  FeatureMatrix features(o.feature_pool_size, count);
#pragma omp parallel for schedule(dynamic, 64)
  for (long s = 0; s < count; ++s) {
    std::vector<std::uint8_t> values;
    sample_refiner_pixels(level, samples.crops[s], samples.current.col(s), mean, origin, side, values);
    std::copy(values.begin(), values.end(), features.col(s).data());
  }
  Eigen::MatrixXf residual = samples.truth - samples.current;
  const int leaves_per_tree = 1 << o.tree_depth;
  level.leaves.resize(mean.size(), static_cast<long>(o.trees_per_level) * leaves_per_tree);
  const TreeGrower grower(features, residual, pool, o);
  std::vector<int> leaf_of;
  for (int t = 0; t < o.trees_per_level; ++t) {
    const Eigen::MatrixXf leaves = grower.grow(level, rng, leaf_of);
    level.leaves.middleCols(static_cast<long>(t) * leaves_per_tree, leaves_per_tree) = leaves;
    for (long s = 0; s < count; ++s) {
      samples.current.col(s) += leaves.col(leaf_of[s]);
      residual.col(s) -= leaves.col(leaf_of[s]);
    }
  }
  return level;
}

}  // namespace

void RefinerAugmentationOptions::validate() const {
  for (double p :
       {photometric_probability, blur_probability, noise_probability, jpeg_probability, occluder_probability})
    if (!(p >= 0.0 && p <= 1.0)) throw Error("landmark refiner options: probabilities must be in [0, 1]");
  if (!(max_gamma >= 1.0 && max_gamma <= 5.0)) throw Error("landmark refiner options: max_gamma must be in [1, 5]");
  if (!(max_blur_sigma >= 0.5 && max_blur_sigma <= 10.0))
    throw Error("landmark refiner options: max_blur_sigma must be in [0.5, 10]");
  if (!(max_noise_sd >= 2.0 && max_noise_sd <= 64.0))
    throw Error("landmark refiner options: max_noise_sd must be in [2, 64]");
}

void LandmarkRefinerTrainingOptions::validate() const {
  augmentation.validate();
  fit.validate();
  if (crop_size < 32 || crop_size > 512) throw Error("landmark refiner options: crop_size must be in [32, 512]");
  if (box_side < 16 || box_side > crop_size)
    throw Error("landmark refiner options: box_side must be in [16, crop_size]");
  if (copies_per_fit < 1 || copies_per_fit > 20)
    throw Error("landmark refiner options: copies_per_fit must be in [1, 20]");
  if (cross_fit_folds < 1 || cross_fit_folds > 10)
    throw Error("landmark refiner options: cross_fit_folds must be in [1, 10]");
  if (fits_per_face < 1 || fits_per_face > 100)
    throw Error("landmark refiner options: fits_per_face must be in [1, 100]");
  for (double sd : {shape_sd, scale_sd, rotation_sd_degrees, translation_sd})
    if (!(sd >= 0.0 && sd < 30.0)) throw Error("landmark refiner options: start errors must be in [0, 30)");
  if (levels < 1 || levels > 50) throw Error("landmark refiner options: levels must be in [1, 50]");
  if (trees_per_level < 1 || trees_per_level > 10000)
    throw Error("landmark refiner options: trees_per_level must be in [1, 10000]");
  if (tree_depth < 1 || tree_depth > 8) throw Error("landmark refiner options: tree_depth must be in [1, 8]");
  if (!(nu > 0.0 && nu <= 1.0)) throw Error("landmark refiner options: nu must be in (0, 1]");
  if (feature_pool_size < 2 || feature_pool_size > 65535)
    throw Error("landmark refiner options: feature_pool_size must be in [2, 65535]");
  if (!(lambda > 0.0)) throw Error("landmark refiner options: lambda must be positive");
  if (test_splits < 1 || test_splits > 1000) throw Error("landmark refiner options: test_splits must be in [1, 1000]");
  if (!(feature_pool_region_padding >= 0.0 && feature_pool_region_padding <= 1.0))
    throw Error("landmark refiner options: the pool's padding must be in [0, 1]");
}

std::string photo_key(const std::string& name) {
  const std::size_t underscore = name.find_last_of('_');
  if (underscore == std::string::npos || underscore + 1 == name.size() || name.size() - underscore > 3) return name;
  for (std::size_t i = underscore + 1; i < name.size(); ++i)
    if (!std::isdigit(static_cast<unsigned char>(name[i]))) return name;
  return name.substr(0, underscore);
}

std::vector<int> cross_fit_fold_of(const std::vector<LabelledImage>& items, int folds) {
  FACETRACK_CHECK(folds >= 1);
  std::map<std::string, int> fold_of_photo;
  std::vector<int> fold(items.size());
  for (std::size_t i = 0; i < items.size(); ++i) {
    const auto [it, added] =
        fold_of_photo.emplace(photo_key(items[i].name), static_cast<int>(fold_of_photo.size()) % folds);
    fold[i] = it->second;
  }
  return fold;
}

Shape2D refiner_reference(const ShapeModel& shape_model, int crop_size, int box_side) {
  const Shape2D mean = shape_model.mean_shape();
  const Eigen::RowVector2d lo = mean.colwise().minCoeff(), hi = mean.colwise().maxCoeff();
  const double scale = box_side / (hi - lo).maxCoeff();
  const Eigen::RowVector2d centre = 0.5 * (lo + hi);
  Shape2D reference = ((mean.rowwise() - centre) * scale).array() + 0.5 * (crop_size - 1);
  return reference;
}

cv::Mat refiner_training_crop(const cv::Mat& image, const SimilarityTransform& crop_to_image, const Shape2D& truth,
                              const LandmarkRefinerTrainingOptions& options, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  cv::Mat crop = warp_refiner_crop(image, crop_to_image, options.crop_size);
  augment(crop, truth, options.augmentation, rng);
  return crop;
}

std::vector<RefinerTrainingFace> refiner_training_fits(const std::vector<LabelledImage>& images, const FaceModel& model,
                                                       const LandmarkRefinerTrainingOptions& options,
                                                       const std::function<void(int, int)>& progress) {
  options.validate();
  const Fitter fitter(model.shape, model.still_image_patches(), model.texture_or_null(),
                      model.texture_regressor_or_null(), options.fit);
  // The fits end as ImageAligner's do: with the fine texture step when the model has one.
  const FineTextureStep fine_step(model.shape, model.still_image_patches(), model.fine_texture_regressor_or_null(),
                                  options.fit);
  const int copies = options.mirroring.enabled ? 2 : 1;
  const int total = static_cast<int>(images.size());
  std::vector<RefinerTrainingFace> faces(images.size() * copies);
  std::atomic<int> done{0};
#pragma omp parallel for schedule(dynamic)
  for (int k = 0; k < total; ++k) {
    const LabelledImage& item = images[k];
    if (item.image.empty()) throw Error("landmark refiner: a training face has no image loaded");
    std::mt19937_64 rng(options.seed * 1000003u + static_cast<std::uint64_t>(k));
    for (int copy = 0; copy < copies; ++copy) {
      RefinerTrainingFace& face = faces[static_cast<std::size_t>(k) * copies + copy];
      face.image = item.image;
      face.truth = item.shape;
      if (copy == 1)
        std::tie(face.image, face.truth) = mirror(item.image, item.shape, options.mirroring.label_x_offset);
      for (int s = 0; s < options.fits_per_face; ++s) {
        const FitResult fit =
            fine_step.apply(face.image, fitter.fit(face.image, perturbed_start(model.shape, face.truth, options, rng)));
        if (!fit.failed()) face.fits.push_back(fit.shape);
      }
    }
    const int now = ++done;
    if (progress) {
#pragma omp critical(refiner_fit_progress)
      progress(now, total);
    }
  }
  faces.erase(std::remove_if(faces.begin(), faces.end(), [](const RefinerTrainingFace& f) { return f.fits.empty(); }),
              faces.end());
  return faces;
}

LandmarkRefiner train_landmark_refiner(const std::vector<RefinerTrainingFace>& faces, const ShapeModel& shape_model,
                                       const LandmarkRefinerTrainingOptions& options, LandmarkRefinerSummary* summary,
                                       const std::function<void(int, int)>& progress) {
  options.validate();
  const long with_fits =
      std::count_if(faces.begin(), faces.end(), [](const RefinerTrainingFace& f) { return !f.fits.empty(); });
  if (with_fits < kLandmarkRefinerMinFaces)
    throw Error("landmark refiner: " + std::to_string(with_fits) + " training faces with fits, fewer than the " +
                std::to_string(kLandmarkRefinerMinFaces) + " needed");
  const Shape2D reference = refiner_reference(shape_model, options.crop_size, options.box_side);
  const double origin_xy = (options.crop_size - options.box_side) / 2;
  const Eigen::Vector2d origin(origin_xy, origin_xy);
  const double side = options.box_side;
  TrainingSamples samples = make_samples(faces, reference, origin, side, options);
  const Eigen::VectorXf mean = samples.truth.rowwise().mean();
  const Eigen::MatrixXf start = samples.current;

  std::mt19937_64 rng(options.seed);
  std::vector<RefinerLevel> levels;
  for (int l = 0; l < options.levels; ++l) {
    if (progress) progress(l, options.levels);
    levels.push_back(train_level(samples, mean, origin, side, options, rng));
  }
  if (progress) progress(options.levels, options.levels);

  if (summary) {
    summary->training_fits = static_cast<int>(samples.crops.size());
    if (reference.rows() == ibug68::kNumPoints) {
      double before = 0.0, after = 0.0;
      for (long s = 0; s < samples.current.cols(); ++s) {
        const SimilarityTransform& to_image = samples.crop_to_image[s];
        before += inter_ocular_nme(to_image.apply(unnormalised(start.col(s), origin, side)), *samples.image_truth[s]);
        after += inter_ocular_nme(to_image.apply(unnormalised(samples.current.col(s), origin, side)),
                                  *samples.image_truth[s]);
      }
      summary->fitted_nme = before / static_cast<double>(samples.crops.size());
      summary->refined_nme = after / static_cast<double>(samples.crops.size());
    }
  }
  return LandmarkRefiner(options.crop_size, reference, origin, side, mean, options.tree_depth, std::move(levels));
}

}  // namespace facetrack
