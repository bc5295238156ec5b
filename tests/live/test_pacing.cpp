// Real-time pacing and the latency histogram.

#include <catch2/catch.hpp>
#include <thread>

#include "facetrack/live/pacing.hpp"

using namespace facetrack;

TEST_CASE("the pacer spreads frames at the frame rate and drops those that are late") {
  RealtimePacer pacer(100.0);  // 10 ms a frame
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < 5; ++i) CHECK(pacer.wait(i));
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  CHECK(elapsed >= 0.039);  // frame 4 is due 40 ms after frame 0
  // A consumer that stalls for 35 ms: the frames that fell behind are dropped, not queued.
  std::this_thread::sleep_for(std::chrono::milliseconds(35));
  int kept = 0;
  for (int i = 5; i < 10; ++i) kept += pacer.wait(i) ? 1 : 0;
  CHECK(pacer.dropped() >= 2);
  CHECK(kept + pacer.dropped() == 5);
}

TEST_CASE("latency quantiles are exact to the 10 microsecond bin") {
  LatencyHistogram h;
  CHECK(h.quantile(0.5) == 0.0);
  for (int i = 1; i <= 100; ++i) h.add(i * 0.1);  // 0.1 ... 10 ms
  CHECK(h.count() == 100);
  CHECK(h.quantile(0.5) == Approx(5.0).margin(0.011));
  CHECK(h.quantile(0.99) == Approx(9.9).margin(0.011));
  CHECK(h.quantile(1.0) == Approx(10.0).margin(1e-9));
  h.add(5000.0);  // beyond the bins
  CHECK(h.quantile(1.0) == 5000.0);
  h.add(std::nan(""));
  CHECK(h.count() == 101);
}
