#include "facetrack/live/pacing.hpp"

#include <algorithm>
#include <cmath>
#include <thread>

#include "facetrack/core/check.hpp"

namespace facetrack {

RealtimePacer::RealtimePacer(double fps) : period_(1.0 / fps) {
  FACETRACK_CHECK(fps > 0 && std::isfinite(fps));
}

bool RealtimePacer::wait(int index) {
  const Clock::time_point now = Clock::now();
  if (!started_) {
    started_ = true;
    start_ = now - std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(index * period_));
  }
  const auto due = [&](int i) {
    return start_ + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(i * period_));
  };
  if (now >= due(index + 1)) {
    ++dropped_;
    return false;
  }
  std::this_thread::sleep_until(due(index));
  return true;
}

void LatencyHistogram::add(double milliseconds) {
  if (!std::isfinite(milliseconds)) return;
  milliseconds = std::max(0.0, milliseconds);
  const auto bin = std::min<long>(kBins, static_cast<long>(milliseconds / kBinMilliseconds));
  ++bins_[static_cast<std::size_t>(bin)];
  ++count_;
  max_ = std::max(max_, milliseconds);
}

double LatencyHistogram::quantile(double q) const {
  if (count_ == 0) return 0.0;
  const auto rank = static_cast<long>(std::ceil(std::clamp(q, 0.0, 1.0) * count_));
  long seen = 0;
  for (int bin = 0; bin < kBins; ++bin) {
    seen += bins_[static_cast<std::size_t>(bin)];
    if (seen >= std::max(1L, rank)) return std::min(max_, (bin + 1) * kBinMilliseconds);
  }
  return max_;
}

}  // namespace facetrack
