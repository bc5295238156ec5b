// The time line of a tracked sequence (sequence_timeline.hpp): frame numbers, the times the
// animation is given, its keyframes, and the frames of a video drawn from the rows. The inputs of
// issue 20 are here, minimised, as rows.

#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

#include "facetrack/core/error.hpp"
#include "facetrack/retarget/sequence_timeline.hpp"

using namespace facetrack;

namespace {

FrameResult row(int frame, double timestamp, bool success = true, std::vector<double> coefficients = {}) {
  FrameResult f;
  f.frame = frame;
  f.timestamp = timestamp;
  f.success = success;
  f.coefficients = std::move(coefficients);
  return f;
}

}  // namespace

TEST_CASE("timestamps that increase are kept") {
  std::vector<FrameResult> frames{row(0, 0.0), row(1, 0.04), row(3, 0.12, false), row(4, 0.16)};
  const SequenceTiming timing = choose_frame_times(frames);
  CHECK(timing.source == TimestampSource::File);
  CHECK(timing.reason.empty());
  CHECK(frames[2].timestamp == 0.12);
  // A failed row's timestamp does not have to increase (other tools write 0 there).
  frames = {row(0, 0.0), row(1, 0.04), row(2, 0.0, false), row(3, 0.12)};
  CHECK(choose_frame_times(frames).source == TimestampSource::File);
  // Unix times are times too.
  frames = {row(0, 1.7e9), row(1, 1.7e9 + 0.04)};
  CHECK(choose_frame_times(frames).source == TimestampSource::File);
}

TEST_CASE("absent or decreasing or out-of-range timestamps become frame / fps; the reason says which") {
  SequenceTimelineOptions options;
  options.fps = 25.0;
  std::vector<FrameResult> frames{row(0, 0.0), row(1, 0.0), row(2, 0.0)};
  SequenceTiming timing = choose_frame_times(frames, options);
  CHECK(timing.source == TimestampSource::FrameRate);
  CHECK(timing.reason == "are absent");
  CHECK(frames[2].timestamp == Approx(2 / 25.0));

  frames = {row(5, 0.3), row(6, 0.2), row(7, 0.4)};
  timing = choose_frame_times(frames, options);
  CHECK(timing.reason == "do not increase: frame 6 at 0.2 s follows frame 5 at 0.3 s");
  CHECK(frames[0].timestamp == Approx(5 / 25.0));

  // Issue 20: one row with the timestamp 1e17 crashed ft-retarget (1e17 + the neutral search's
  // seconds is 1e17 in a double, so no frame was in the search window).
  frames = {row(0, 1e17)};
  timing = choose_frame_times(frames, options);
  CHECK(timing.source == TimestampSource::FrameRate);
  CHECK_THAT(timing.reason, Catch::StartsWith("are out of range: 1e+17 s at frame 0"));
  CHECK(frames[0].timestamp == 0.0);
  for (double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(), -2e10}) {
    frames = {row(0, 0.0), row(1, bad)};
    CHECK(choose_frame_times(frames, options).source == TimestampSource::FrameRate);
    CHECK(std::isfinite(frames[1].timestamp));
  }
  // One row at 0 keeps it: there is nothing to be absent from.
  frames = {row(3, 0.0)};
  CHECK(choose_frame_times(frames, options).source == TimestampSource::File);
}

TEST_CASE("frame numbers must increase: a duplicated row is the input's fault") {
  // Issue 20: duplicated frames reached the glTF writer, which blamed the output file.
  std::vector<FrameResult> frames{row(0, 0.0), row(1, 0.04), row(1, 0.04)};
  CHECK_THROWS_WITH(choose_frame_times(frames),
                    "frame 1 follows frame 1: frame numbers must increase (a duplicated or reordered row)");
  frames = {row(2, 0.0), row(1, 0.04)};
  CHECK_THROWS_AS(choose_frame_times(frames), Error);
  frames = {row(-1, 0.0)};
  CHECK_THROWS_WITH(choose_frame_times(frames), Catch::StartsWith("frame number -1 is outside [0, "));
}

TEST_CASE("the keyframes are the frames with coefficients, at their times") {
  const std::vector<std::string> names{"jawOpen", "eyeBlink_L"};
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<FrameResult> frames{row(0, 0.0, true, {0.1, 0.2}), row(1, 0.04, false),
                                        row(2, 0.08, true, {nan, nan}), row(3, 0.12, true, {0.3, 0.4})};
  const MorphAnimation animation = keyframe_animation(frames, names);
  CHECK(animation.names == names);
  REQUIRE(animation.times == std::vector<double>{0.0, 0.12});
  CHECK(animation.weights(1, 0) == 0.3);
  CHECK(animation.weights(1, 1) == 0.4);
  CHECK(has_coefficients(frames[0]));
  CHECK_FALSE(has_coefficients(frames[2]));
  CHECK_THROWS_WITH(keyframe_animation({row(0, 0.0, false)}, names), Catch::Contains("no frame was retargeted"));
  CHECK_THROWS_WITH(keyframe_animation({row(0, 0.0, true, {0.1})}, names), Catch::Contains("1 coefficients for 2"));
}

TEST_CASE("a video drawn from the rows has a frame per frame number; a jump beyond the limit is refused") {
  CHECK(drawn_frame_count({}) == 0);
  CHECK(drawn_frame_count({row(0, 0.0), row(1, 0.0), row(4, 0.0)}) == 5);
  // Issue 20: the last frame 1,000,000 made --render draw a million frames.
  const std::vector<FrameResult> jump{row(0, 0.0), row(1, 0.04), row(1'000'000, 0.08)};
  CHECK_THROWS_WITH(
      drawn_frame_count(jump),
      Catch::Contains("999998 frames without a row (frame 1000000 follows frame 1), more than the 18000"));
  CHECK_THROWS_WITH(drawn_frame_count({row(50'000, 0.0)}), Catch::Contains("the first row is frame 50000"));
  SequenceTimelineOptions options;
  options.max_missing_frames = 1'000'000;
  CHECK(drawn_frame_count(jump, options) == 1'000'001);
  options.max_missing_frames = -1;
  CHECK_THROWS_AS(drawn_frame_count(jump, options), Error);
}
