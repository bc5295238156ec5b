#include "facetrack/patches/patch_expert_training.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <numeric>
#include <opencv2/imgproc.hpp>
#include <random>

#include "facetrack/core/error.hpp"
#include "facetrack/core/landmarks.hpp"
#include "linear_svm.hpp"

namespace facetrack {

void PatchTrainingOptions::validate() const {
  if (patch_size < 3 || patch_size > kMaxPatchSize || patch_size % 2 == 0)
    throw Error("patch experts: patch_size must be odd and in [3, " + std::to_string(kMaxPatchSize) + "]");
  if (channels < 1 || channels > kMaxPatchChannels) throw Error("patch experts: channels must be 1 or 2");
  if (scales.empty()) throw Error("patch experts: at least one scale is needed");
  for (double s : scales)
    if (!(s >= 10.0 && s <= 200.0)) throw Error("patch experts: scales are inter-ocular pixels in [10, 200]");
  // The SVM's training matrix grows with the negatives: 100 per ring and image is already
  // gigabytes on the full data set.
  const auto in_range = [](int n) { return n >= 0 && n <= 100; };
  if (!in_range(close_negatives) || !in_range(near_negatives) || !in_range(far_negatives))
    throw Error("patch experts: the negatives per ring must be in [0, 100]");
  if (close_negatives + near_negatives + far_negatives == 0) throw Error("patch experts: need some negatives");
  if (!(svm_cost > 0.0)) throw Error("patch experts: svm_cost must be positive");
  if (!(scale_jitter >= 0.0 && scale_jitter < 0.5)) throw Error("patch experts: scale_jitter must be in [0, 0.5)");
  if (!(rotation_jitter >= 0.0 && rotation_jitter < 1.0))
    throw Error("patch experts: rotation_jitter must be in [0, 1) radians");
  if (!(calibration_fraction > 0.0 && calibration_fraction < 0.5))
    throw Error("patch experts: calibration_fraction must be in (0, 0.5)");
}

namespace {

// The search window used for calibration, and the margin of the training frames.
constexpr int kCalibrationWindow = 15;
constexpr int kFrameMargin = 24;

// One training face warped into one reference scale.
struct FrameSample {
  std::vector<cv::Mat> channels;  // patch_channels() of the face warped into the scale's frame
  Shape2D points;                 // the labelled landmarks in the frame
};

cv::Mat patch_at(const cv::Mat& image, const Eigen::Vector2d& centre, int size) {
  cv::Mat patch;
  cv::getRectSubPix(image, cv::Size(size, size),
                    cv::Point2f(static_cast<float>(centre.x()), static_cast<float>(centre.y())), patch, CV_32F);
  normalise_patch(patch);
  return patch;
}

// A displacement of length in [lo, hi] in a uniformly random direction.
Eigen::Vector2d random_shift(std::mt19937& rng, double lo, double hi) {
  std::uniform_real_distribution<double> angle(0.0, 2.0 * M_PI), length(lo, hi);
  const double a = angle(rng), l = length(rng);
  return {l * std::cos(a), l * std::sin(a)};
}

std::vector<FrameSample> warp_samples(const std::vector<LabelledImage>& images, const ShapeModel& shape_model,
                                      const ReferenceFrame& frame, const PatchTrainingOptions& options, unsigned seed) {
  const Shape2D mean = shape_model.mean_shape();
  const bool add_mirrored = options.add_mirrored;
  const int channels = options.channels;
  // The jitter of each sample's frame pose is drawn up front so that it does not depend on
  // the threads' schedule.
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::vector<std::pair<double, double>> jitter(images.size() * 2);
  for (auto& j : jitter) j = {1.0 + options.scale_jitter * unit(rng), options.rotation_jitter * unit(rng)};
  const int copies = add_mirrored ? 2 : 1;
  std::vector<FrameSample> samples(images.size() * copies);
#pragma omp parallel for schedule(dynamic)
  for (int i = 0; i < static_cast<int>(images.size()); ++i) {
    for (int copy = 0; copy < copies; ++copy) {
      cv::Mat image = images[i].image;
      Shape2D shape = images[i].shape;
      if (copy == 1) std::tie(image, shape) = mirror(image, shape);
      // The fitter sees faces whose pose it has not found exactly yet, so the experts learn
      // from faces slightly off in scale and in-plane rotation too (about the face's centre).
      SimilarityTransform pose = align_similarity(mean, shape);
      const auto [scale, angle] = jitter[static_cast<std::size_t>(i * 2 + copy)];
      pose = pose * SimilarityTransform::from_scale_rotation(scale, angle, 0.0, 0.0);
      const SimilarityTransform to_frame = frame.image_to_frame(pose);
      samples[static_cast<std::size_t>(i * copies + copy)] = {patch_channels(frame.warp(image, to_frame), channels),
                                                              to_frame.apply(shape)};
    }
  }
  return samples;
}

PatchExpert train_expert(const std::vector<FrameSample>& samples, std::size_t calibration_start, int landmark,
                         const PatchTrainingOptions& options, unsigned seed) {
  std::mt19937 rng(seed);
  const int size = options.patch_size;
  const int per_sample = 1 + options.close_negatives + options.near_negatives + options.far_negatives;
  const int training = static_cast<int>(calibration_start);
  const int channels = options.channels;
  const int area = size * size;
  Eigen::MatrixXf features(training * per_sample, channels * area);
  std::vector<int> labels;
  labels.reserve(features.rows());
  std::uniform_real_distribution<double> jitter(-options.positive_jitter, options.positive_jitter);
  int row = 0;
  auto add = [&](const FrameSample& sample, const Eigen::Vector2d& at, int label) {
    for (int c = 0; c < channels; ++c) {
      const cv::Mat patch = patch_at(sample.channels[c], at, size);
      for (int k = 0; k < area; ++k) features(row, c * area + k) = patch.at<float>(k / size, k % size);
    }
    labels.push_back(label);
    ++row;
  };
  for (int k = 0; k < training; ++k) {
    const Eigen::Vector2d truth = samples[k].points.row(landmark).transpose();
    add(samples[k], truth + Eigen::Vector2d(jitter(rng), jitter(rng)), 1);
    for (int n = 0; n < options.close_negatives; ++n) add(samples[k], truth + random_shift(rng, 1.5, 4.0), -1);
    for (int n = 0; n < options.near_negatives; ++n) add(samples[k], truth + random_shift(rng, 4.0, 10.0), -1);
    for (int n = 0; n < options.far_negatives; ++n) add(samples[k], truth + random_shift(rng, 10.0, 20.0), -1);
  }
  const detail::LinearSvm svm = detail::train_linear_svm(features, labels, options.svm_cost, seed);

  // The weights of a normalised (zero-mean) patch act only through their zero-mean part.
  PatchExpert expert;
  for (int c = 0; c < channels; ++c) {
    cv::Mat w(size, size, CV_32F);
    for (int k = 0; k < area; ++k) w.at<float>(k / size, k % size) = static_cast<float>(svm.weights(c * area + k));
    w -= cv::mean(w)[0];
    expert.weights.push_back(w);
  }

  // Calibration on held-out response maps: the grid position nearest the truth is "aligned",
  // every other position is not. The window's centre is jittered so the truth is not always
  // in the middle.
  std::vector<double> x;
  std::vector<int> y;
  const int half = kCalibrationWindow / 2;
  for (std::size_t k = calibration_start; k < samples.size(); ++k) {
    const Eigen::Vector2d truth = samples[k].points.row(landmark).transpose();
    const Eigen::Vector2d shift(std::round(jitter(rng) * 4), std::round(jitter(rng) * 4));
    const Eigen::Vector2d centre = truth + shift;
    const int side = kCalibrationWindow + size - 1;
    cv::Mat score = cv::Mat::zeros(kCalibrationWindow, kCalibrationWindow, CV_32F);
    for (int c = 0; c < channels; ++c) {
      cv::Mat region, ncc;
      cv::getRectSubPix(samples[k].channels[c], cv::Size(side, side),
                        cv::Point2f(static_cast<float>(centre.x()), static_cast<float>(centre.y())), region, CV_32F);
      cv::matchTemplate(region, expert.weights[c], ncc, cv::TM_CCOEFF_NORMED);
      score += cv::norm(expert.weights[c]) * ncc;
    }
    const cv::Mat& ncc = score;
    const int tc = half - static_cast<int>(shift.x()), tr = half - static_cast<int>(shift.y());
    for (int r = 0; r < ncc.rows; ++r) {
      for (int c = 0; c < ncc.cols; ++c) {
        x.push_back(ncc.at<float>(r, c));
        y.push_back(r == tr && c == tc ? 1 : 0);
      }
    }
  }
  detail::fit_logistic(x, y, expert.alpha, expert.beta);
  return expert;
}

}  // namespace

PatchExperts train_patch_experts(const std::vector<LabelledImage>& images, const ShapeModel& shape_model,
                                 const PatchTrainingOptions& options,
                                 const std::function<void(const std::string&, int, int)>& progress) {
  options.validate();
  if (images.size() < 10) throw Error("patch experts: need at least 10 training images");
  for (const auto& item : images)
    if (item.image.empty()) throw Error("patch experts: image not loaded for " + item.name);

  // Hold out a random subset of the images (with their mirrors) for calibration: shuffle the
  // images once, and put the held-out ones last.
  std::vector<LabelledImage> shuffled = images;
  std::mt19937 rng(options.seed);
  std::shuffle(shuffled.begin(), shuffled.end(), rng);
  const int copies = options.add_mirrored ? 2 : 1;
  const auto held_out =
      static_cast<std::size_t>(std::max(2.0, std::round(images.size() * options.calibration_fraction)));
  const std::size_t calibration_start = (shuffled.size() - held_out) * copies;

  std::vector<PatchScale> scales;
  const int landmarks = shape_model.num_points();
  for (std::size_t s = 0; s < options.scales.size(); ++s) {
    const std::string stage = "patch experts, scale " + std::to_string(s + 1) + "/" +
                              std::to_string(options.scales.size()) + " (IOD " +
                              std::to_string(static_cast<int>(options.scales[s])) + " px)";
    PatchScale scale;
    scale.frame = ReferenceFrame::make(shape_model, options.scales[s], kFrameMargin);
    const std::vector<FrameSample> samples =
        warp_samples(shuffled, shape_model, scale.frame, options, options.seed * 31u + static_cast<unsigned>(s));
    scale.experts.resize(static_cast<std::size_t>(landmarks));
    std::atomic<int> done{0};
#pragma omp parallel for schedule(dynamic)
    for (int i = 0; i < landmarks; ++i) {
      scale.experts[static_cast<std::size_t>(i)] = train_expert(
          samples, calibration_start, i, options, options.seed * 7919u + static_cast<unsigned>(s * 1000 + i));
      const int finished = ++done;
#pragma omp critical
      if (progress) progress(stage, finished, landmarks);
    }
    scales.push_back(std::move(scale));
  }
  return PatchExperts(options.patch_size, options.channels, std::move(scales));
}

}  // namespace facetrack
