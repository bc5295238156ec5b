#include "facetrack/patches/patch_expert_training.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "facetrack/core/error.hpp"
#include "facetrack/core/landmarks.hpp"
#include "linear_svm.hpp"
#include "neural_expert.hpp"

namespace facetrack {

void PatchTrainingOptions::validate() const {
  if (patch_size < 3 || patch_size > kMaxPatchSize || patch_size % 2 == 0)
    throw Error("patch experts: patch_size must be odd and in [3, " + std::to_string(kMaxPatchSize) + "]");
  if (!valid_patch_channels(channels)) throw Error("patch experts: channels must be 1, 2, 4, 5 or 6");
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
  if (hidden_units < 0 || hidden_units > kMaxNeurons)
    throw Error("patch experts: hidden_units must be in [0, " + std::to_string(kMaxNeurons) + "]");
  if (neural_epochs < 1 || neural_epochs > 1000) throw Error("patch experts: neural_epochs must be in [1, 1000]");
  if (!(neural_weight_decay >= 0.0 && neural_weight_decay < 1.0))
    throw Error("patch experts: neural_weight_decay must be in [0, 1)");
  if (!(scale_jitter >= 0.0 && scale_jitter < 0.5)) throw Error("patch experts: scale_jitter must be in [0, 0.5)");
  if (!(rotation_jitter >= 0.0 && rotation_jitter < 1.0))
    throw Error("patch experts: rotation_jitter must be in [0, 1) radians");
  if (!(calibration_fraction > 0.0 && calibration_fraction < 0.5))
    throw Error("patch experts: calibration_fraction must be in (0, 0.5)");
  augmentation.validate();
}

bool PatchAugmentationOptions::changes_appearance() const {
  return max_shading > 0.0 || max_gamma > 1.0 || max_blur > 0.0 || max_noise > 0.0 || min_jpeg_quality > 0;
}

void PatchAugmentationOptions::validate() const {
  // Each copy adds the warped frames of every face to memory and the SVMs' training rows.
  if (copies < 1 || copies > 8) throw Error("patch experts: augmentation copies must be in [1, 8]");
  if (!(max_shading >= 0.0 && max_shading < 1.0)) throw Error("patch experts: max_shading must be in [0, 1)");
  if (!(max_gamma >= 1.0 && max_gamma <= 4.0)) throw Error("patch experts: max_gamma must be in [1, 4]");
  if (!(max_blur >= 0.0 && max_blur <= 5.0)) throw Error("patch experts: max_blur must be in [0, 5] frame pixels");
  if (!(max_noise >= 0.0 && max_noise <= 64.0)) throw Error("patch experts: max_noise must be in [0, 64] grey levels");
  if (min_jpeg_quality != 0 && (min_jpeg_quality < 5 || min_jpeg_quality > 95))
    throw Error("patch experts: min_jpeg_quality must be 0 (none) or in [5, 95]");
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

// How one warped copy of a training face differs from the photo: its frame pose (relative
// scale and rotation) and its appearance (PatchAugmentationOptions).
struct FrameChange {
  double scale = 1.0, angle = 0.0;
  double shading = 0.0, shading_direction = 0.0, gamma = 1.0, blur = 0.0, noise = 0.0;
  int jpeg_quality = 0;  // 0: no re-compression
  std::uint64_t noise_seed = 0;
};

// The changes of every copy, drawn up front in one sequence so that they do not depend on the
// threads' schedule (without appearance changes, the draws are those of the pose alone).
std::vector<FrameChange> draw_changes(std::size_t count, const PatchTrainingOptions& options, unsigned seed) {
  const PatchAugmentationOptions& a = options.augmentation;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0), fraction(0.0, 1.0);
  std::vector<FrameChange> changes(count);
  for (FrameChange& c : changes) {
    c.scale = 1.0 + options.scale_jitter * unit(rng);
    c.angle = options.rotation_jitter * unit(rng);
    if (!a.changes_appearance()) continue;
    c.shading = a.max_shading * fraction(rng);
    c.shading_direction = M_PI * unit(rng);
    c.gamma = std::exp(std::log(a.max_gamma) * unit(rng));
    c.blur = a.max_blur * fraction(rng);
    c.noise = a.max_noise * fraction(rng);
    if (a.min_jpeg_quality > 0) c.jpeg_quality = std::uniform_int_distribution<int>(a.min_jpeg_quality, 95)(rng);
    c.noise_seed = rng();
  }
  return changes;
}

// The frame (8-bit grey) with the appearance change applied, in a camera's order.
cv::Mat change_appearance(const cv::Mat& frame_image, const FrameChange& c) {
  cv::Mat f;
  frame_image.convertTo(f, CV_32F, 1.0 / 255.0);
  if (c.shading > 0.0) {
    const double dx = std::cos(c.shading_direction), dy = std::sin(c.shading_direction);
    const double half_extent = 0.5 * (std::abs(dx) * f.cols + std::abs(dy) * f.rows);
    for (int r = 0; r < f.rows; ++r) {
      float* row = f.ptr<float>(r);
      for (int col = 0; col < f.cols; ++col) {
        const double along = (dx * (col - 0.5 * f.cols) + dy * (r - 0.5 * f.rows)) / half_extent;  // -1..1
        row[col] = static_cast<float>(std::min(1.0, row[col] * (1.0 + c.shading * along)));
      }
    }
  }
  if (c.gamma != 1.0) cv::pow(f, c.gamma, f);
  if (c.blur > 0.05) cv::GaussianBlur(f, f, cv::Size(), c.blur, c.blur, cv::BORDER_REPLICATE);
  if (c.noise > 0.0) {
    cv::Mat noise(f.size(), CV_32F);
    cv::RNG(c.noise_seed).fill(noise, cv::RNG::NORMAL, 0.0, c.noise / 255.0);
    f += noise;
  }
  cv::Mat out;
  f.convertTo(out, CV_8U, 255.0);  // saturates
  if (c.jpeg_quality > 0) {
    std::vector<uchar> bytes;
    cv::imencode(".jpg", out, bytes, {cv::IMWRITE_JPEG_QUALITY, c.jpeg_quality});
    out = cv::imdecode(bytes, cv::IMREAD_GRAYSCALE);
  }
  return out;
}

// Every training face (and its mirror) warped into the frame `options.augmentation.copies`
// times; sample (i * mirrors + m) * copies + k is copy k of image i (m = 1: its mirror).
std::vector<FrameSample> warp_samples(const std::vector<LabelledImage>& images, const ShapeModel& shape_model,
                                      const ReferenceFrame& frame, const PatchTrainingOptions& options, unsigned seed) {
  const Shape2D mean = shape_model.mean_shape();
  const int mirrors = options.mirroring.enabled ? 2 : 1;
  const int copies = options.augmentation.copies;
  const int channels = options.channels;
  const bool appearance = options.augmentation.changes_appearance();
  // Two mirror slots per image whether or not mirrors are added, as before augmentation.
  const std::vector<FrameChange> changes = draw_changes(images.size() * 2 * copies, options, seed);
  std::vector<FrameSample> samples(images.size() * mirrors * copies);
#pragma omp parallel for schedule(dynamic)
  for (int i = 0; i < static_cast<int>(images.size()); ++i) {
    for (int m = 0; m < mirrors; ++m) {
      cv::Mat image = images[i].image;
      Shape2D shape = images[i].shape;
      if (m == 1) std::tie(image, shape) = mirror(image, shape, options.mirroring.label_x_offset);
      const SimilarityTransform pose = align_similarity(mean, shape);
      for (int k = 0; k < copies; ++k) {
        // The fitter sees faces whose pose it has not found exactly yet, so the experts learn
        // from faces slightly off in scale and in-plane rotation too (about the face's centre).
        const FrameChange& c = changes[static_cast<std::size_t>((i * 2 + m) * copies + k)];
        const SimilarityTransform to_frame =
            frame.image_to_frame(pose * SimilarityTransform::from_scale_rotation(c.scale, c.angle, 0.0, 0.0));
        cv::Mat warped = frame.warp(image, to_frame);
        if (appearance) warped = change_appearance(warped, c);
        samples[static_cast<std::size_t>((i * mirrors + m) * copies + k)] = {patch_channels(warped, channels),
                                                                             to_frame.apply(shape)};
      }
    }
  }
  return samples;
}

// The zero-mean templates of a weight vector laid out as the features are (channel-major, each
// channel's patch row-major): the mean acts on no normalised patch.
std::vector<cv::Mat> templates_of(const Eigen::Ref<const Eigen::VectorXf>& w, int channels, int size) {
  const int area = size * size;
  std::vector<cv::Mat> templates;
  for (int c = 0; c < channels; ++c) {
    cv::Mat t(size, size, CV_32F);
    for (int k = 0; k < area; ++k) t.at<float>(k / size, k % size) = w(c * area + k);
    t -= cv::mean(t)[0];
    templates.push_back(t);
  }
  return templates;
}

PatchExpert linear_expert(const Eigen::MatrixXf& features, const std::vector<int>& labels,
                          const PatchTrainingOptions& options, unsigned seed) {
  const detail::LinearSvm svm = detail::train_linear_svm(features, labels, options.svm_cost, seed);
  PatchExpert expert;
  expert.weights = templates_of(svm.weights.cast<float>(), options.channels, options.patch_size);
  return expert;
}

PatchExpert neural_expert(const Eigen::MatrixXf& features, const std::vector<int>& labels,
                          const PatchTrainingOptions& options, unsigned seed) {
  detail::NeuralExpertTraining training;
  training.hidden_units = options.hidden_units;
  training.epochs = options.neural_epochs;
  training.weight_decay = options.neural_weight_decay;
  const detail::NeuralExpertWeights net = detail::train_neural_expert(features, labels, training, seed);
  PatchExpert expert;
  for (int u = 0; u < options.hidden_units; ++u) {
    PatchNeuron neuron;
    neuron.weights = templates_of(net.hidden.col(u), options.channels, options.patch_size);
    neuron.bias = net.hidden_bias(u);
    neuron.output_weight = net.output(u);
    expert.neurons.push_back(std::move(neuron));
  }
  return expert;  // the output bias is the calibration's to absorb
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
  PatchExpert expert = options.hidden_units > 0 ? neural_expert(features, labels, options, seed)
                                                 : linear_expert(features, labels, options, seed);

  // Calibration on held-out response maps: the grid position nearest the truth is "aligned",
  // every other position is not. The window's centre is jittered so the truth is not always
  // in the middle. The expert alone, as a one-landmark set, gives the score maps its responses
  // will calibrate.
  const PatchExperts uncalibrated(size, channels, {PatchScale{ReferenceFrame{}, {expert}}});
  std::vector<double> x;
  std::vector<int> y;
  const int half = kCalibrationWindow / 2;
  for (std::size_t k = calibration_start; k < samples.size(); ++k) {
    const Eigen::Vector2d truth = samples[k].points.row(landmark).transpose();
    const Eigen::Vector2d shift(std::round(jitter(rng) * 4), std::round(jitter(rng) * 4));
    const Eigen::Vector2d centre = truth + shift;
    const cv::Mat ncc = uncalibrated.score_map(samples[k].channels, 0, 0, centre, kCalibrationWindow);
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
  const int copies = (options.mirroring.enabled ? 2 : 1) * options.augmentation.copies;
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
