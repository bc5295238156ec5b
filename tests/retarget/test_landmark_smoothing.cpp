#include <catch2/catch.hpp>
#include <random>

#include "facetrack/core/error.hpp"
#include "facetrack/retarget/landmark_smoothing.hpp"

using namespace facetrack;

namespace {

// A face whose outer eye corners (36, 45) are 100 px apart, so that pixels are the smoother's
// reference pixels: every point at (x + 100 [i = 45], y).
FrameResult frame_at(int t, double x, double y = 0.0) {
  FrameResult f;
  f.frame = t;
  f.timestamp = t / 30.0;
  f.success = true;
  f.shape = Shape2D::Zero(68, 2);
  f.shape.col(0).setConstant(x);
  f.shape.col(1).setConstant(y);
  f.shape(45, 0) += 100.0;
  return f;
}

FrameResult lost_frame(int t) {
  FrameResult f;
  f.frame = t;
  f.timestamp = t / 30.0;
  return f;
}

void add_noise(FrameResult& f, double deviation, std::mt19937& rng) {
  std::normal_distribution<double> noise(0.0, deviation);
  for (Eigen::Index i = 0; i < f.shape.size(); ++i) f.shape.data()[i] += noise(rng);
}

std::vector<SmoothedFrame> run(LandmarkSmoother& smoother, const std::vector<FrameResult>& frames) {
  std::vector<SmoothedFrame> out;
  for (const auto& f : frames)
    for (auto& ready : smoother.push(f)) out.push_back(std::move(ready));
  for (auto& ready : smoother.finish()) out.push_back(std::move(ready));
  return out;
}

LandmarkSmoothingOptions with_radius(int radius) {
  LandmarkSmoothingOptions options;
  options.radius = radius;
  return options;
}

}  // namespace

TEST_CASE("landmark smoothing: each frame waits for radius later ones; finish() releases the rest in order") {
  LandmarkSmoother smoother(with_radius(3));
  for (int t = 0; t < 3; ++t) CHECK(smoother.push(frame_at(t, t)).empty());
  for (int t = 3; t < 10; ++t) {
    const auto ready = smoother.push(frame_at(t, t));
    REQUIRE(ready.size() == 1);
    CHECK(ready[0].frame.frame == t - 3);
  }
  const auto rest = smoother.finish();
  REQUIRE(rest.size() == 3);
  for (int i = 0; i < 3; ++i) CHECK(rest[static_cast<std::size_t>(i)].frame.frame == 7 + i);

  LandmarkSmoother none(with_radius(0));
  const auto at_once = none.push(frame_at(0, 5.0));
  REQUIRE(at_once.size() == 1);
  CHECK(at_once[0].smoothed.isApprox(at_once[0].frame.shape));
}

TEST_CASE("landmark smoothing: the noise is measured and smoothed down to the target, in reference pixels") {
  const double deviation = 0.6;  // pixels = reference pixels here
  for (const double scale : {1.0, 0.5}) {  // the same face at half the size and half the noise in pixels
    CAPTURE(scale);
    std::mt19937 rng(7);
    std::vector<FrameResult> frames;
    for (int t = 0; t < 600; ++t) {
      frames.push_back(frame_at(t, 200.0));
      add_noise(frames.back(), deviation, rng);
      frames.back().shape *= scale;
    }
    LandmarkSmoother smoother;  // target 0.3, radius 6
    const auto out = run(smoother, frames);
    CHECK(smoother.noise() == Approx(deviation).epsilon(0.1));
    // (0.6 / 0.3)^2 / (2 sqrt(pi)) = 1.13 frames, which leaves a quarter of the variance.
    CHECK(smoother.sigma() == Approx(1.13).epsilon(0.2));
    double variance = 0;
    long n = 0;
    for (std::size_t t = 60; t + 6 < out.size(); ++t) {
      Shape2D error = (out[t].smoothed - frames[t].shape) / scale;
      error += (frames[t].shape / scale - frame_at(0, 200.0).shape);  // the truth is constant
      variance += error.squaredNorm();
      n += error.size();
    }
    CHECK(std::sqrt(variance / static_cast<double>(n)) == Approx(0.3).epsilon(0.15));
  }
}

TEST_CASE("landmark smoothing: zero phase (a steady motion under noise stays where it is), tracked points kept") {
  // The y coordinates and the x of points 0-9 zigzag by +-1 px (white-noise-like, more than half
  // of the coordinates, so that the noise is measured high); the other x move steadily.
  std::vector<FrameResult> frames;
  for (int t = 0; t < 60; ++t) {
    FrameResult f = frame_at(t, 100 + 2.5 * t, t % 2 ? 1.0 : -1.0);
    for (int i = 0; i < 10; ++i) f.shape(i, 0) += t % 2 ? 1.0 : -1.0;
    frames.push_back(f);
  }
  LandmarkSmoother smoother;
  const auto out = run(smoother, frames);
  REQUIRE(out.size() == 60);
  CHECK(smoother.sigma() > 1.0);
  for (int t = 10; t < 50; ++t) {  // away from the ends, whose windows are one-sided
    const auto& f = out[static_cast<std::size_t>(t)];
    CHECK(f.smoothed(17, 0) == Approx(100 + 2.5 * t).margin(1e-9));
    CHECK(std::abs(f.smoothed(17, 1)) < 0.5);  // the zigzag averaged out
    CHECK(f.frame.shape == frames[static_cast<std::size_t>(t)].shape);
  }
}

TEST_CASE("landmark smoothing: landmarks as steady as facetrack's own are left alone") {
  std::mt19937 rng(3);
  std::vector<FrameResult> frames;
  for (int t = 0; t < 300; ++t) {
    frames.push_back(frame_at(t, 200.0));
    add_noise(frames.back(), 0.13, rng);  // the tracker's white noise on the demo video
  }
  LandmarkSmoother smoother;
  const auto out = run(smoother, frames);
  CHECK(smoother.sigma() < 0.1);
  for (std::size_t t = 0; t < out.size(); ++t) CHECK(out[t].smoothed.isApprox(frames[t].shape, 1e-6));
}

TEST_CASE("landmark smoothing: windows stop at a lost face and at a gap in the frame numbers") {
  // Frames 0-9 at x = 10, frame 10 lost, 11-20 at 50, then frames 40-49 (a gap) at 90, each with
  // 0.5 px of noise, which the smoothing averages (sigma about 0.8 frames).
  std::mt19937 rng(11);
  std::vector<FrameResult> frames;
  std::vector<double> run_x;
  for (int t = 0; t < 50; ++t) {
    if (t == 10) {
      frames.push_back(lost_frame(t));
      run_x.push_back(NAN);
      continue;
    }
    if (t > 20 && t < 40) continue;
    const double x = t < 10 ? 10.0 : t < 40 ? 50.0 : 90.0;
    frames.push_back(frame_at(t, x));
    add_noise(frames.back(), 0.5, rng);
    run_x.push_back(x);
  }
  LandmarkSmoother smoother;
  const auto out = run(smoother, frames);
  REQUIRE(out.size() == frames.size());
  CHECK(smoother.sigma() > 0.5);
  for (std::size_t i = 0; i < out.size(); ++i) {
    CHECK(out[i].frame.frame == frames[i].frame);
    if (!frames[i].success) {
      CHECK(out[i].smoothed.size() == 0);
      continue;
    }
    // A weight of a few percent on a frame of another run would move a point by a pixel or more.
    const Shape2D truth = frame_at(frames[i].frame, run_x[i]).shape;
    CHECK((out[i].smoothed - truth).cwiseAbs().maxCoeff() < 2.0);
  }
  // The frame before the loss comes out when the loss arrives, without waiting for 6 more.
  LandmarkSmoother early;
  early.push(frame_at(0, 1));
  CHECK(early.push(lost_frame(1)).size() == 2);
}

TEST_CASE("landmark smoothing: bad options are refused") {
  LandmarkSmoothingOptions options;
  options.radius = -1;
  CHECK_THROWS_AS(LandmarkSmoother(options), Error);
  options.radius = 31;
  CHECK_THROWS_AS(LandmarkSmoother(options), Error);
  options = {};
  options.target_noise = 0.0;
  CHECK_THROWS_AS(LandmarkSmoother(options), Error);
  options.target_noise = std::nan("");
  CHECK_THROWS_AS(LandmarkSmoother(options), Error);
  options = {};
  options.noise_frames = 0;
  CHECK_THROWS_AS(LandmarkSmoother(options), Error);
}
