#pragma once
// Patch experts (the paper's eqs. 3-4): one linear SVM per landmark on a normalised 11 x 11
// patch, at several reference scales, with a logistic calibration of its output.
//
// A patch is normalised to zero mean and unit norm before the dot product, so the SVM score
// over a search window is an affine function of the normalised cross-correlation between the
// window and the (zero-mean) weight template: response maps are one cv::matchTemplate call
// (TM_CCOEFF_NORMED) per landmark, and the calibration absorbs the SVM's norm and bias:
//
//     p(aligned | x) = 1 / (1 + exp(-(alpha * ncc(x) + beta)))      (alpha = -rho, beta = -eps)

#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "facetrack/geometry.hpp"
#include "facetrack/reference_frame.hpp"

namespace facetrack {

class ModelFile;

struct PatchExpert {
  cv::Mat weights;     // CV_32F, patch_size x patch_size, zero mean
  double alpha = 1.0;  // logistic calibration of the normalised cross-correlation
  double beta = 0.0;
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
  PatchExperts(int patch_size, std::vector<PatchScale> scales);

  int patch_size() const { return patch_size_; }
  int num_scales() const { return static_cast<int>(scales_.size()); }
  int num_landmarks() const { return scales_.empty() ? 0 : static_cast<int>(scales_[0].experts.size()); }
  const PatchScale& scale(int s) const { return scales_.at(static_cast<std::size_t>(s)); }
  bool empty() const { return scales_.empty(); }

  // The response map of landmark `landmark` at scale `s`, over a window x window grid of
  // integer offsets centred on `centre` (reference-frame pixels of `frame_image`, which was
  // warped with that scale's frame). `window` must be odd.
  ResponseMap response(const cv::Mat& frame_image, int s, int landmark, const Eigen::Vector2d& centre,
                       int window) const;

  static constexpr std::uint32_t kSectionVersion = 1;
  void write(ModelFile& file) const;                // section "PTCH"
  static PatchExperts read(const ModelFile& file);  // throws Error if missing or malformed

 private:
  int patch_size_ = 0;
  std::vector<PatchScale> scales_;
};

// Zero mean, unit norm (a flat patch becomes all zeros). `patch` is CV_32F.
void normalise_patch(cv::Mat& patch);

}  // namespace facetrack
