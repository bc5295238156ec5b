#include "facetrack/retarget/landmark_smoothing.hpp"

#include <algorithm>
#include <cmath>

#include "facetrack/core/check.hpp"
#include "facetrack/core/error.hpp"

namespace facetrack {

void LandmarkSmoothingOptions::validate() const {
  if (radius < 0 || radius > 30) throw Error("landmark smoothing: radius must be in [0, 30] frames");
  if (!(target_noise > 0) || !std::isfinite(target_noise))
    throw Error("landmark smoothing: target_noise must be positive");
  if (noise_frames < 1) throw Error("landmark smoothing: noise_frames must be at least 1");
}

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kLeftEyeOuter = 36, kRightEyeOuter = 45;

bool continues_run(const FrameResult& previous, const FrameResult& next) {
  return previous.success && next.success && next.frame == previous.frame + 1;
}

// The white noise that three consecutive frames show, reference pixels: the median |second
// difference| of their coordinates made a standard deviation (white noise of deviation s has
// second differences of deviation sqrt(6) s).
double white_noise(const Shape2D& before, const Shape2D& frame, const Shape2D& after) {
  const double inter_ocular = (frame.row(kLeftEyeOuter) - frame.row(kRightEyeOuter)).norm();
  if (!(inter_ocular > 0)) return NAN;
  Eigen::ArrayXd d = (after - 2 * frame + before).array().abs().reshaped();
  const auto middle = d.begin() + d.size() / 2;
  std::nth_element(d.begin(), middle, d.end());
  return 1.4826 * *middle / std::sqrt(6.0) * 100.0 / inter_ocular;
}

}  // namespace

LandmarkSmoother::LandmarkSmoother(LandmarkSmoothingOptions options) : options_(options) { options_.validate(); }

double LandmarkSmoother::sigma() const {
  const double ratio = noise_ / options_.target_noise;
  return std::min(0.5 * options_.radius, ratio * ratio / (2 * std::sqrt(kPi)));
}

// The newest frame completes the second difference of the one before it.
void LandmarkSmoother::measure_noise() {
  const std::size_t n = pending_.size();
  if (n < 3 || !continues_run(pending_[n - 3], pending_[n - 2]) || !continues_run(pending_[n - 2], pending_[n - 1]))
    return;
  const double sample = white_noise(pending_[n - 3].shape, pending_[n - 2].shape, pending_[n - 1].shape);
  if (!std::isfinite(sample)) return;
  ++noise_samples_;
  noise_ += (sample - noise_) / std::min(noise_samples_, options_.noise_frames);
}

SmoothedFrame LandmarkSmoother::smooth(std::size_t index) const {
  SmoothedFrame out{pending_[index], {}};
  if (!out.frame.success) return out;
  const double s = sigma();
  auto weight = [s](std::size_t d) { return s > 0 ? std::exp(-0.5 * static_cast<double>(d * d) / (s * s)) : 0.0; };
  Shape2D sum = out.frame.shape;
  double total = 1.0;
  const std::size_t radius = static_cast<std::size_t>(options_.radius);
  for (std::size_t d = 1; d <= radius && d <= index && continues_run(pending_[index - d], pending_[index - d + 1]); ++d) {
    sum += weight(d) * pending_[index - d].shape;
    total += weight(d);
  }
  for (std::size_t d = 1; d <= radius && index + d < pending_.size() &&
                          continues_run(pending_[index + d - 1], pending_[index + d]);
       ++d) {
    sum += weight(d) * pending_[index + d].shape;
    total += weight(d);
  }
  out.smoothed = sum / total;
  return out;
}

// The frame at `index` can be smoothed once `radius` later frames have come, or its run ended
// before that (a later frame without a face, or after a gap).
bool LandmarkSmoother::ready(std::size_t index) const {
  if (!pending_[index].success) return true;
  const std::size_t last = std::min(pending_.size() - 1, index + static_cast<std::size_t>(options_.radius));
  for (std::size_t i = index; i < last; ++i)
    if (!continues_run(pending_[i], pending_[i + 1])) return true;
  return last - index == static_cast<std::size_t>(options_.radius);
}

std::vector<SmoothedFrame> LandmarkSmoother::push(FrameResult frame) {
  FACETRACK_CHECK(pending_.empty() || frame.frame > pending_.back().frame);
  pending_.push_back(std::move(frame));
  measure_noise();
  std::vector<SmoothedFrame> out;
  for (; released_ < pending_.size() && ready(released_); ++released_) out.push_back(smooth(released_));
  for (; released_ > static_cast<std::size_t>(options_.radius); --released_)
    pending_.pop_front();  // keep only the past that the next frames' windows reach
  return out;
}

std::vector<SmoothedFrame> LandmarkSmoother::finish() {
  std::vector<SmoothedFrame> ready;
  for (; released_ < pending_.size(); ++released_) ready.push_back(smooth(released_));
  pending_.clear();
  released_ = 0;
  return ready;
}

}  // namespace facetrack
