#include "facetrack/patches/patch_experts.hpp"

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "cross_correlation.hpp"
#include "logistic.hpp"
#include "facetrack/core/check.hpp"
#include "facetrack/core/error.hpp"
#include "facetrack/core/model_file.hpp"

namespace facetrack {

namespace {

// cv::getRectSubPix(image, (side, side), centre, region, CV_32F) for a CV_32F image: the same
// bilinear weights and sums, in the same order (so the same values, bit for bit: the tracker's
// trajectory amplifies any rounding change), but inlined and vectorisable over each row, and
// into a reused buffer. A region that reaches the image border goes to OpenCV, which replicates
// the border.
// The bilinear rows of extract_region: region(r, c) from image's pixels at (ix + c, iy + r) and
// their right and lower neighbours, weights by the fractions a (x) and b (y). GCC builds it
// for AVX2 too (eight lanes rather than SSE2's four) and picks one at load time by the CPU;
// that build has no FMA, so its products and sums round exactly as the baseline's.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
__attribute__((target_clones("avx2", "default")))
#endif
void interpolate_rows(const cv::Mat& image, int ix, int iy, float a, float b, cv::Mat& region) {
  const float a11 = (1.f - a) * (1.f - b), a12 = a * (1.f - b), a21 = (1.f - a) * b, a22 = a * b;
  const int side = region.cols;
  for (int r = 0; r < region.rows; ++r) {
    const float* __restrict top = image.ptr<float>(iy + r) + ix;
    const float* __restrict bottom = image.ptr<float>(iy + r + 1) + ix;
    float* __restrict out = region.ptr<float>(r);
    for (int c = 0; c < side; ++c) out[c] = top[c] * a11 + top[c + 1] * a12 + bottom[c] * a21 + bottom[c + 1] * a22;
  }
}

void extract_region(const cv::Mat& image, int side, cv::Point2f centre, cv::Mat& region) {
  FACETRACK_CHECK(image.type() == CV_32F);
  const float x = centre.x - (side - 1) * 0.5f, y = centre.y - (side - 1) * 0.5f;
  const int ix = cvFloor(x), iy = cvFloor(y);
  if (!(0 <= ix && ix < image.cols - side && 0 <= iy && iy < image.rows - side)) {
    cv::getRectSubPix(image, cv::Size(side, side), centre, region, CV_32F);
    return;
  }
  const float a = x - static_cast<float>(ix), b = y - static_cast<float>(iy);
  region.create(side, side, CV_32F);
  interpolate_rows(image, ix, iy, a, b, region);
}

}  // namespace

void normalise_patch(cv::Mat& patch) {
  FACETRACK_CHECK(patch.type() == CV_32F);
  patch -= cv::mean(patch)[0];
  const double norm = cv::norm(patch);
  if (norm > 1e-9)
    patch /= norm;
  else
    patch.setTo(0);
}

bool valid_patch_channels(int num_channels) {
  return num_channels >= 1 && num_channels <= kMaxPatchChannels && num_channels != 3;
}

namespace {

// The gradient magnitude shared between `bins` orientation bins over 180 degrees (bin b centred
// on b * 180 / bins degrees), linearly between the two nearest.
void split_by_orientation(const cv::Mat& dx, const cv::Mat& dy, const cv::Mat& magnitude, int bins,
                          std::vector<cv::Mat>& channels) {
  const int first = static_cast<int>(PatchChannel::FirstOrientation);
  for (int b = 0; b < bins; ++b) channels[first + b] = cv::Mat::zeros(magnitude.size(), CV_32F);
  const float bins_per_degree = static_cast<float>(bins) / 180.0f;
  for (int r = 0; r < magnitude.rows; ++r) {
    const float *gx = dx.ptr<float>(r), *gy = dy.ptr<float>(r), *m = magnitude.ptr<float>(r);
    for (int c = 0; c < magnitude.cols; ++c) {
      const float degrees = cv::fastAtan2(gy[c], gx[c]);  // 0..360
      const float position = std::fmod(degrees, 180.0f) * bins_per_degree;
      const int low = static_cast<int>(position) % bins, high = (low + 1) % bins;
      const float w = position - std::floor(position);
      channels[first + low].ptr<float>(r)[c] += (1.0f - w) * m[c];
      channels[first + high].ptr<float>(r)[c] += w * m[c];
    }
  }
}

}  // namespace

std::vector<cv::Mat> patch_channels(const cv::Mat& frame_image, int num_channels) {
  FACETRACK_CHECK(valid_patch_channels(num_channels));
  std::vector<cv::Mat> channels(static_cast<std::size_t>(num_channels));
  frame_image.convertTo(channels[0], CV_32F);
  if (num_channels > 1) {
    cv::Mat dx, dy;
    cv::Sobel(channels[0], dx, CV_32F, 1, 0, 3);
    cv::Sobel(channels[0], dy, CV_32F, 0, 1, 3);
    cv::magnitude(dx, dy, channels[1]);
    if (num_channels > 2) split_by_orientation(dx, dy, channels[1], num_channels - 2, channels);
  }
  return channels;
}

PatchExperts::PatchExperts(int patch_size, int num_channels, std::vector<PatchScale> scales)
    : patch_size_(patch_size), num_channels_(num_channels), scales_(std::move(scales)) {
  FACETRACK_CHECK(patch_size_ % 2 == 1);
  FACETRACK_CHECK(valid_patch_channels(num_channels_));
  const auto add_norms = [this](const std::vector<cv::Mat>& weights) {
    FACETRACK_CHECK(static_cast<int>(weights.size()) >= num_channels_);
    for (int c = 0; c < num_channels_; ++c) {
      weight_norms_.push_back(cv::norm(weights[c]));
      template_norms_.push_back(detail::template_norm(weights[c]));
    }
  };
  for (const PatchScale& scale : scales_) {
    FACETRACK_CHECK(scale.experts.size() == scales_.front().experts.size());
    for (const PatchExpert& expert : scale.experts) {
      norm_offsets_.push_back(weight_norms_.size());
      if (!expert.is_neural()) add_norms(expert.weights);
      for (const PatchNeuron& neuron : expert.neurons) add_norms(neuron.weights);
    }
  }
}

std::size_t PatchExperts::norm_offset(int s, int landmark) const {
  return norm_offsets_[static_cast<std::size_t>(s) * static_cast<std::size_t>(num_landmarks()) +
                       static_cast<std::size_t>(landmark)];
}

namespace {

// score += weight * ncc, in float as cv::Mat's scaling and cv::scaleAdd compute it (the same
// values, without the matrix expressions' temporaries); score = weight * ncc when `first`.
void accumulate_scaled(const cv::Mat& ncc, float weight, bool first, cv::Mat& score) {
  if (first) score.create(ncc.size(), CV_32F);
  for (int r = 0; r < ncc.rows; ++r) {
    const float* in = ncc.ptr<float>(r);
    float* out = score.ptr<float>(r);
    if (first) {
      for (int k = 0; k < ncc.cols; ++k) out[k] = in[k] * weight;
    } else {
      for (int k = 0; k < ncc.cols; ++k) out[k] += weight * in[k];
    }
  }
}

}  // namespace

void PatchExperts::linear_score(const std::vector<cv::Mat>& regions, const PatchExpert& expert, std::size_t norms,
                                cv::Mat& score) const {
  thread_local cv::Mat ncc;
  for (int c = 0; c < num_channels_; ++c) {
    const std::size_t k = norms + static_cast<std::size_t>(c);
    detail::normalised_cross_correlation(regions[c], expert.weights[c], template_norms_[k], c == 0 ? score : ncc);
    if (c == 0) {
      accumulate_scaled(score, static_cast<float>(weight_norms_[k]), true, score);
    } else {
      accumulate_scaled(ncc, static_cast<float>(weight_norms_[k]), false, score);
    }
  }
}

void PatchExperts::neural_score(const std::vector<cv::Mat>& regions, const PatchExpert& expert, std::size_t norms,
                                cv::Mat& score) const {
  thread_local cv::Mat ncc, unit;
  for (std::size_t u = 0; u < expert.neurons.size(); ++u) {
    const PatchNeuron& neuron = expert.neurons[u];
    for (int c = 0; c < num_channels_; ++c) {
      const std::size_t k = norms + u * static_cast<std::size_t>(num_channels_) + static_cast<std::size_t>(c);
      detail::normalised_cross_correlation(regions[c], neuron.weights[c], template_norms_[k], ncc);
      accumulate_scaled(ncc, static_cast<float>(weight_norms_[k]), c == 0, unit);
    }
    FACETRACK_CHECK(unit.isContinuous());
    detail::logistic_in_place(unit.ptr<float>(0), unit.rows * unit.cols, 1.0f, static_cast<float>(neuron.bias));
    accumulate_scaled(unit, static_cast<float>(neuron.output_weight), u == 0, score);
  }
}

cv::Mat PatchExperts::score_map(const std::vector<cv::Mat>& channels, int s, int landmark, const Eigen::Vector2d& centre,
                                int window) const {
  FACETRACK_CHECK(window % 2 == 1);
  FACETRACK_CHECK(static_cast<int>(channels.size()) >= num_channels_);
  const PatchExpert& expert = scale(s).experts.at(static_cast<std::size_t>(landmark));
  const int side = window + patch_size_ - 1;
  const cv::Point2f at(static_cast<float>(centre.x()), static_cast<float>(centre.y()));
  // Reused between calls (68 landmarks, several steps a frame): no allocation but the map's.
  thread_local std::vector<cv::Mat> regions;
  regions.resize(static_cast<std::size_t>(num_channels_));
  for (int c = 0; c < num_channels_; ++c) extract_region(channels[c], side, at, regions[c]);
  const std::size_t norms = norm_offset(s, landmark);
  cv::Mat score;
  if (expert.is_neural()) {
    neural_score(regions, expert, norms, score);
  } else {
    linear_score(regions, expert, norms, score);
  }
  return score;
}

ResponseMap PatchExperts::response(const std::vector<cv::Mat>& channels, int s, int landmark,
                                   const Eigen::Vector2d& centre, int window, double temperature) const {
  const PatchExpert& expert = scale(s).experts.at(static_cast<std::size_t>(landmark));
  ResponseMap map;
  map.probability = score_map(channels, s, landmark, centre, window);
  // Calibrated probability, eq. 3, over the map's values in one run (the map is continuous).
  // (Not cv::Mat::forEach or matrix expressions: they would hand these few hundred values to
  // OpenCV's thread pool or allocate, which costs more than the work.)
  FACETRACK_CHECK(map.probability.isContinuous());
  detail::logistic_in_place(map.probability.ptr<float>(0), map.probability.rows * map.probability.cols,
                            static_cast<float>(expert.alpha / temperature), static_cast<float>(expert.beta / temperature));
  const double half = (window - 1) / 2.0;
  map.origin = centre - Eigen::Vector2d(half, half);
  return map;
}

namespace {

void write_templates(ByteWriter& out, const std::vector<cv::Mat>& templates, int channels, int patch_size) {
  FACETRACK_CHECK(static_cast<int>(templates.size()) == channels);
  for (const cv::Mat& channel : templates) {
    Eigen::MatrixXf w(patch_size, patch_size);
    for (int r = 0; r < patch_size; ++r)
      for (int c = 0; c < patch_size; ++c) w(r, c) = channel.at<float>(r, c);
    out.matrix_f32(w);
  }
}

std::vector<cv::Mat> read_templates(ByteReader& in, int channels, int patch_size) {
  std::vector<cv::Mat> templates;
  for (int channel = 0; channel < channels; ++channel) {
    const Eigen::MatrixXf w = in.matrix_f32();
    if (w.rows() != patch_size || w.cols() != patch_size) in.fail("corrupt (patch expert of the wrong size)");
    cv::Mat weights(patch_size, patch_size, CV_32F);
    for (int r = 0; r < patch_size; ++r)
      for (int c = 0; c < patch_size; ++c) weights.at<float>(r, c) = w(r, c);
    templates.push_back(weights);
  }
  return templates;
}

}  // namespace

void PatchExperts::write(ModelFile& file, const SectionTag& section) const {
  ByteWriter out;
  out.i32(patch_size_);
  out.i32(num_channels_);
  out.u32(static_cast<std::uint32_t>(scales_.size()));
  for (const auto& s : scales_) {
    out.f64(s.frame.inter_ocular);
    out.f64(s.frame.model_to_frame.a);
    out.f64(s.frame.model_to_frame.b);
    out.f64(s.frame.model_to_frame.tx);
    out.f64(s.frame.model_to_frame.ty);
    out.i32(s.frame.size.width);
    out.i32(s.frame.size.height);
    out.u32(static_cast<std::uint32_t>(s.experts.size()));
    for (const auto& e : s.experts) {
      out.u32(static_cast<std::uint32_t>(e.neurons.size()));
      if (!e.is_neural()) write_templates(out, e.weights, num_channels_, patch_size_);
      for (const PatchNeuron& neuron : e.neurons) {
        write_templates(out, neuron.weights, num_channels_, patch_size_);
        out.f64(neuron.bias);
        out.f64(neuron.output_weight);
      }
      out.f64(e.alpha);
      out.f64(e.beta);
    }
  }
  file.add(section, kSectionVersion, out);
}

PatchExperts PatchExperts::read(const ModelFile& file, const SectionTag& section) {
  if (file.section(section).version < kOldestSectionVersion)
    throw Error(file.source() + ", section " + tag_string(section) + ": version " +
                std::to_string(file.section(section).version) +
                " is from a development build of facetrack; retrain the model with ft-train");
  const std::uint32_t version = file.section(section).version;
  ByteReader in = file.reader(section, kSectionVersion);
  const int patch_size = in.i32();
  if (patch_size < 3 || patch_size > kMaxPatchSize || patch_size % 2 == 0) in.fail("corrupt (bad patch size)");
  const int num_channels = in.i32();
  if (!valid_patch_channels(num_channels)) in.fail("corrupt (bad number of feature channels)");
  const std::uint32_t count = in.u32();
  if (count == 0 || count > 16) in.fail("corrupt (bad number of scales)");
  std::vector<PatchScale> scales(count);
  for (auto& s : scales) {
    s.frame.inter_ocular = in.f64();
    s.frame.model_to_frame.a = in.f64();
    s.frame.model_to_frame.b = in.f64();
    s.frame.model_to_frame.tx = in.f64();
    s.frame.model_to_frame.ty = in.f64();
    s.frame.size.width = in.i32();
    s.frame.size.height = in.i32();
    if (s.frame.size.width <= 0 || s.frame.size.height <= 0 || s.frame.size.width > 4096 ||
        s.frame.size.height > 4096 || !(s.frame.inter_ocular > 0))
      in.fail("corrupt (bad reference frame)");
    const std::uint32_t experts = in.u32();
    if (experts == 0 || experts > 1000) in.fail("corrupt (bad number of landmarks)");
    s.experts.resize(experts);
    for (auto& e : s.experts) {
      const std::uint32_t neurons = version >= 4 ? in.u32() : 0;
      if (neurons > kMaxNeurons) in.fail("corrupt (bad number of hidden units)");
      if (neurons == 0) e.weights = read_templates(in, num_channels, patch_size);
      e.neurons.resize(neurons);
      for (PatchNeuron& neuron : e.neurons) {
        neuron.weights = read_templates(in, num_channels, patch_size);
        neuron.bias = in.f64();
        neuron.output_weight = in.f64();
        if (!std::isfinite(neuron.bias) || !std::isfinite(neuron.output_weight)) in.fail("corrupt (hidden unit)");
      }
      e.alpha = in.f64();
      e.beta = in.f64();
    }
    if (s.experts.size() != scales.front().experts.size()) in.fail("corrupt (scales with different landmark counts)");
  }
  in.expect_end();
  return PatchExperts(patch_size, num_channels, std::move(scales));
}

}  // namespace facetrack
