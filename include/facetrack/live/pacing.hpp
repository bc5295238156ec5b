#pragma once
// Real time for a live output: pacing a recorded video at its own frame rate (ft-track
// --realtime), and the latency from a frame's capture to its output being sent.

#include <chrono>
#include <cstdint>
#include <vector>

namespace facetrack {

// Frame i of a video is due `i / fps` seconds after the first was read. wait() sleeps until the
// frame is due; a frame whose successor is already due when its turn comes is to be dropped (read
// but not processed), so that a slow consumer falls behind by at most one frame instead of
// drifting later and later.
class RealtimePacer {
 public:
  using Clock = std::chrono::steady_clock;
  explicit RealtimePacer(double fps);  // fps > 0 (FACETRACK_CHECK)

  // For frame `index` (increasing): sleeps until it is due; returns false when it should be
  // dropped. The clock starts at the first call.
  bool wait(int index);
  int dropped() const { return dropped_; }

 private:
  double period_;
  bool started_ = false;
  Clock::time_point start_;
  int dropped_ = 0;
};

// Latencies in milliseconds, counted in 10 microsecond bins up to one second (and one bin
// beyond), so that a session of any length takes the same memory; quantiles are exact to the bin.
class LatencyHistogram {
 public:
  void add(double milliseconds);
  int count() const { return count_; }
  // The q-quantile (q in [0, 1]: 0.5 the median, 0.99 the p99) in milliseconds, the upper edge
  // of its bin; 0 without samples. Beyond one second: the largest sample.
  double quantile(double q) const;
  double max() const { return max_; }

 private:
  static constexpr double kBinMilliseconds = 0.01;
  static constexpr int kBins = 100000;  // 1 s
  std::vector<std::uint32_t> bins_ = std::vector<std::uint32_t>(kBins + 1, 0);
  int count_ = 0;
  double max_ = 0.0;
};

}  // namespace facetrack
