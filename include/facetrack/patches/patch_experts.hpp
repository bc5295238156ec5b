#pragma once
// Patch experts (the paper's eqs. 3-4): one linear SVM per landmark on a normalised 11 x 11
// patch, at several reference scales, with a logistic calibration of its output.
//
// An expert looks at one or more feature channels of the patch (the grey levels, and their
// gradient magnitude, which responds to edges whatever their polarity). Each channel's patch is
// normalised to zero mean and unit norm before the dot product, so the SVM score over a search
// window is a weighted sum of normalised cross-correlations between the window and each
// channel's zero-mean weight template (what cv::matchTemplate's TM_CCOEFF_NORMED computes):
//
//     score(x) = sum_c |w_c| ncc(channel_c around x, w_c)        (the SVM's w^T psi, eq. 4)
//     p(aligned | x) = 1 / (1 + exp(-(alpha * score(x) + beta)))  (eq. 3; alpha = -rho, beta = -eps)
//
// where the logistic absorbs the SVM's bias. A nonlinear expert (PatchExpert::neurons) puts
// several such scores through logistic hidden units and sums them before the same calibration.

#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "facetrack/core/geometry.hpp"
#include "facetrack/core/section_tag.hpp"
#include "facetrack/patches/reference_frame.hpp"

namespace facetrack {

class ModelFile;

// The feature channels an expert can use, in this order: the grey levels, the gradient
// magnitude, then (with more than 2 channels) the gradient magnitude split into num_channels - 2
// orientation bins over 180 degrees, the first centred on vertical edges (a horizontal gradient),
// each pixel shared linearly between its two nearest bins. Unlike the first two, which a linear
// expert could almost read from the grey levels, the bins say which way the edges run whatever
// their contrast.
enum class PatchChannel { Intensity = 0, GradientMagnitude = 1, FirstOrientation = 2 };
constexpr int kMaxPatchChannels = 6;
// The largest patch side a model file may hold (odd, in reference-frame pixels).
constexpr int kMaxPatchSize = 63;
// The most hidden units a nonlinear expert in a model file may have.
constexpr int kMaxNeurons = 64;

// The feature images of a reference-frame image (CV_32F each): channel 0 the grey levels,
// channel 1 (if num_channels > 1) the Sobel gradient magnitude, channels 2.. its orientation
// bins (PatchChannel). num_channels is 1, 2, 4, 5 or 6 (3 would be one bin, the magnitude again).
std::vector<cv::Mat> patch_channels(const cv::Mat& frame_image, int num_channels);
bool valid_patch_channels(int num_channels);

// A hidden unit of a nonlinear expert: a linear expert's score (its templates' weighted
// correlations with the patch, plus a bias) through the logistic function.
struct PatchNeuron {
  std::vector<cv::Mat> weights;  // one CV_32F patch_size x patch_size zero-mean template per channel
  double bias = 0.0;
  double output_weight = 1.0;  // v_k below
};

// A linear expert scores a window by its templates (`weights`); a nonlinear one, when `neurons`
// is not empty, by a layer of hidden units (the neurons of CLNF's local neural fields, without
// their spatial terms), which can respond to a combination of edges that no single template
// describes:
//
//     score(x) = sum_k v_k / (1 + exp(-(sum_c |w_kc| ncc(channel_c around x, w_kc) + b_k)))
//
// Either score goes through the same calibration, eq. 3.
struct PatchExpert {
  // A linear expert's CV_32F patch_size x patch_size zero-mean template per channel (empty for a
  // nonlinear one, whose templates are its neurons').
  std::vector<cv::Mat> weights;
  std::vector<PatchNeuron> neurons;  // empty: a linear expert
  double alpha = 1.0;            // logistic calibration of the score
  double beta = 0.0;
  bool is_neural() const { return !neurons.empty(); }
};

// The experts of all landmarks at one reference scale.
struct PatchScale {
  ReferenceFrame frame;
  std::vector<PatchExpert> experts;  // one per landmark
};

// A probability map over a search window: map(r, c) is the calibrated probability that the
// landmark is at `origin + (c, r)` in reference-frame pixels.
struct ResponseMap {
  cv::Mat probability;  // CV_32F, window x window
  Eigen::Vector2d origin;
};

class PatchExperts {
 public:
  PatchExperts() = default;
  PatchExperts(int patch_size, int num_channels, std::vector<PatchScale> scales);

  int patch_size() const { return patch_size_; }
  int num_scales() const { return static_cast<int>(scales_.size()); }
  int num_landmarks() const { return scales_.empty() ? 0 : static_cast<int>(scales_[0].experts.size()); }
  int num_channels() const { return num_channels_; }
  const PatchScale& scale(int s) const { return scales_.at(static_cast<std::size_t>(s)); }
  bool empty() const { return scales_.empty(); }
  // The hidden units of the first expert (0: linear experts; a trained set is all of one kind).
  int hidden_units() const { return empty() ? 0 : static_cast<int>(scales_[0].experts[0].neurons.size()); }

  // The response map of landmark `landmark` at scale `s`, over a window x window grid of
  // integer offsets centred on `centre`, in reference-frame pixels of `channels` (the
  // patch_channels() of an image warped with that scale's frame). `window` must be odd.
  // `temperature` > 1 flattens the calibrated map (its logit is divided by it).
  ResponseMap response(const std::vector<cv::Mat>& channels, int s, int landmark, const Eigen::Vector2d& centre,
                       int window, double temperature = 1.0) const;
  // The expert's score over the same grid before its calibration (the score of the comment at
  // PatchExpert), CV_32F window x window.
  cv::Mat score_map(const std::vector<cv::Mat>& channels, int s, int landmark, const Eigen::Vector2d& centre,
                    int window) const;

  // Version 2 added the feature channels; version 3 the orientation channels (4-6 channels, the
  // same layout: version 2 sections, of 1 or 2 channels, read as before); version 4 the
  // nonlinear experts (a count of hidden units before each expert; versions 2-3 are all
  // linear). Version 1 files (single channel, from before any release) are refused with a
  // request to retrain.
  static constexpr std::uint32_t kSectionVersion = 4;
  static constexpr std::uint32_t kOldestSectionVersion = 2;
  // The frontal experts' section; profile views use the same layout under their own tags
  // (ProfileViews::kPositiveYawTag and kNegativeYawTag, profile_views.hpp).
  static constexpr SectionTag kSectionTag = make_tag("PTCH");
  void write(ModelFile& file, const SectionTag& tag = kSectionTag) const;
  // Throws Error if missing or malformed.
  static PatchExperts read(const ModelFile& file, const SectionTag& tag = kSectionTag);

 private:
  // The linear expert's score map over the window, into `score`.
  void linear_score(const std::vector<cv::Mat>& regions, const PatchExpert& expert, std::size_t norms,
                    cv::Mat& score) const;
  // The nonlinear expert's.
  void neural_score(const std::vector<cv::Mat>& regions, const PatchExpert& expert, std::size_t norms,
                    cv::Mat& score) const;
  // Per scale and landmark (flattened), the offset of the expert's first template in the norms
  // below; then one entry per template (per channel, of each hidden unit in turn): cv::norm of
  // the weights and the correlation's own template norm, computed once rather than at each of a
  // frame's hundreds of response maps.
  std::size_t norm_offset(int s, int landmark) const;
  int patch_size_ = 0;
  int num_channels_ = 1;
  std::vector<PatchScale> scales_;
  std::vector<std::size_t> norm_offsets_;
  std::vector<double> weight_norms_, template_norms_;
};

// Zero mean, unit norm (a flat patch becomes all zeros). `patch` is CV_32F.
void normalise_patch(cv::Mat& patch);

}  // namespace facetrack
