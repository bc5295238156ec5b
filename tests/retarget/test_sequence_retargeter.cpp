#include <catch2/catch.hpp>
#include <numeric>

#include "facetrack/core/error.hpp"
#include "facetrack/retarget/sequence_retargeter.hpp"
#include "retarget_fixtures.hpp"

using namespace facetrack;
using namespace facetrack::testing;

namespace {

// An avatar that is only its 68 landmarks (the user is the avatar itself) and a 3D landmark
// model with the avatar's neutral as its mean.
struct Scene {
  Avatar avatar;
  LandmarkModel3D landmark_model;
};

Scene make_scene() {
  const Points3D neutral = face_points();
  std::vector<int> landmarks(68);
  std::iota(landmarks.begin(), landmarks.end(), 0);
  Avatar avatar(neutral, random_deltas(neutral, 4, 5, 1.0), {"a", "b", "c", "d"}, landmark_triangulation(neutral),
                landmarks, "synthetic");
  Eigen::MatrixXd basis = Eigen::MatrixXd::Zero(204, 2);
  for (int i = 0; i < 68; ++i) {
    basis(3 * i, 0) = 0.05 * neutral(i, 0);  // wider
    basis(3 * i + 2, 1) = 0.05;              // deeper
  }
  return {avatar, LandmarkModel3D(neutral, basis)};
}

// Frame t at 10 fps: a smooth expression, zero (neutral) at t = 0, seen frontally.
FrameResult synthetic_frame(const Avatar& avatar, int t, Eigen::VectorXd* truth = nullptr) {
  Eigen::VectorXd b(4);
  for (int j = 0; j < 4; ++j) b(j) = 0.5 - 0.5 * std::cos(0.07 * t * (j + 1));
  WeakPerspectivePose pose;
  pose.scale = 12.0;
  pose.rotation = Eigen::Vector3d(0.02, 0.1 * std::sin(0.05 * t), 0.0);
  pose.translation = Eigen::Vector2d(320, 240);
  FrameResult f;
  f.frame = t;
  f.timestamp = t / 10.0;
  f.success = true;
  f.confidence = 0.5;
  f.shape = pose.project(avatar.landmarks(b));
  if (truth) *truth = b;
  return f;
}

}  // namespace

TEST_CASE("sequence retargeter: holds frames until the neutral window has passed, then streams them") {
  const Scene scene = make_scene();
  SequenceRetargetOptions options;
  options.neutral.search_seconds = 2.0;
  options.smoothing.radius = 0;  // no look-ahead: the next test case has it
  SequenceRetargeter retargeter(scene.avatar, scene.landmark_model, {}, options);
  std::vector<FrameResult> out;
  for (int t = 0; t < 20; ++t) {
    CHECK(retargeter.push(synthetic_frame(scene.avatar, t)).empty());
    CHECK_FALSE(retargeter.neutral());
  }
  // Frame 20 is 2 s after frame 0: the choice is made and all 21 frames come out in order.
  out = retargeter.push(synthetic_frame(scene.avatar, 20));
  REQUIRE(retargeter.neutral());
  REQUIRE(out.size() == 21);
  for (int t = 0; t < 21; ++t) CHECK(out[static_cast<std::size_t>(t)].frame == t);
  // From then on every frame comes back at once; a lost frame has no coefficients.
  FrameResult lost;
  lost.frame = 21;
  lost.timestamp = 2.1;
  const auto lost_out = retargeter.push(lost);
  REQUIRE(lost_out.size() == 1);
  CHECK_FALSE(lost_out[0].success);
  CHECK(lost_out[0].coefficients.empty());
  CHECK(retargeter.push(synthetic_frame(scene.avatar, 22)).size() == 1);
  CHECK(retargeter.finish().empty());
  CHECK(retargeter.statistics().frames == 23);
  CHECK(retargeter.statistics().retargeted == 22);
}

TEST_CASE("sequence retargeter: frames wait for the smoothing's look-ahead and keep their tracked landmarks") {
  const Scene scene = make_scene();
  SequenceRetargetOptions options;
  options.neutral_frame = 0;
  options.smoothing.radius = 3;
  SequenceRetargeter retargeter(scene.avatar, scene.landmark_model, {}, options);
  std::vector<FrameResult> pushed, out;
  for (int t = 0; t < 10; ++t) {
    pushed.push_back(synthetic_frame(scene.avatar, t));
    const auto ready = retargeter.push(pushed.back());
    REQUIRE(ready.size() == (t < 3 ? 0u : 1u));
    for (const auto& f : ready) out.push_back(f);
  }
  for (const auto& f : retargeter.finish()) out.push_back(f);
  REQUIRE(out.size() == 10);
  for (std::size_t t = 0; t < out.size(); ++t) {
    CHECK(out[t].frame == static_cast<int>(t));
    CHECK(out[t].coefficients.size() == 4);
    CHECK(out[t].shape == pushed[t].shape);  // the tracker's landmarks are written, not the smoothed ones
  }

  // Live, the look-ahead is live_smoothing_radius (0 by default): every frame at once.
  options.neutral_frame = -1;
  options.mode = CalibrationMode::Live;
  options.refine_in_background = false;
  SequenceRetargeter live(scene.avatar, scene.landmark_model, {}, options);
  for (int t = 0; t < 5; ++t) CHECK(live.push(synthetic_frame(scene.avatar, t)).size() == 1);
}

TEST_CASE("sequence retargeter: with the user = the avatar, recovers the coefficients; short sequences finish") {
  const Scene scene = make_scene();
  SequenceRetargetOptions options;
  options.neutral_frame = 0;                // the truth's neutral frame
  options.retarget.coefficient_weight = 0;  // no ridge: noise-free frames are then fitted exactly
  options.smoothing.radius = 0;             // nor averaged with their neighbours
  SequenceRetargeter retargeter(scene.avatar, scene.landmark_model, {}, options);
  std::vector<Eigen::VectorXd> truth(60);
  std::vector<FrameResult> out;
  for (int t = 0; t < 60; ++t)
    for (auto& f : retargeter.push(synthetic_frame(scene.avatar, t, &truth[static_cast<std::size_t>(t)])))
      out.push_back(std::move(f));
  REQUIRE(out.size() == 60);  // a given neutral frame needs no waiting
  double error = 0;
  for (const auto& f : out) {
    REQUIRE(f.coefficients.size() == 4);
    for (int j = 0; j < 4; ++j)
      error += std::abs(f.coefficients[static_cast<std::size_t>(j)] - truth[static_cast<std::size_t>(f.frame)](j));
  }
  CHECK(error / (60 * 4) < 0.02);

  // A sequence shorter than the window is retargeted at finish().
  SequenceRetargeter automatic(scene.avatar, scene.landmark_model, {}, SequenceRetargetOptions{});
  for (int t = 0; t < 5; ++t) CHECK(automatic.push(synthetic_frame(scene.avatar, t)).empty());
  CHECK(automatic.finish().size() == 5);
}

TEST_CASE("sequence retargeter: a neutral frame that never comes or was lost, and no face at all, are errors") {
  const Scene scene = make_scene();
  SequenceRetargetOptions options;
  options.neutral_frame = 100;
  SequenceRetargeter late(scene.avatar, scene.landmark_model, {}, options);
  late.push(synthetic_frame(scene.avatar, 0));
  CHECK_THROWS_WITH(late.finish(), Catch::Contains("no frame 100"));

  options.neutral_frame = 1;
  SequenceRetargeter untracked(scene.avatar, scene.landmark_model, {}, options);
  untracked.push(synthetic_frame(scene.avatar, 0));
  FrameResult lost;
  lost.frame = 1;
  CHECK_THROWS_WITH(untracked.push(lost), Catch::Contains("was not tracked"));

  SequenceRetargeter nothing(scene.avatar, scene.landmark_model, {}, SequenceRetargetOptions{});
  nothing.push(lost);
  CHECK_THROWS_WITH(nothing.finish(), Catch::Contains("no frame was tracked"));

  options.neutral_frame = -2;
  CHECK_THROWS_AS(SequenceRetargeter(scene.avatar, scene.landmark_model, {}, options), Error);
}

TEST_CASE("lift_to_3d: the lifted points project onto the image and keep the model's depth") {
  const Points3D model = face_points();
  WeakPerspectivePose pose;
  pose.scale = 9.0;
  pose.rotation = Eigen::Vector3d(0.1, -0.3, 0.05);
  pose.translation = Eigen::Vector2d(200, 150);
  Shape2D image = pose.project(model);
  image(30, 0) += 2.0;  // the observed shape differs from the model's projection
  const Points3D lifted = lift_to_3d(image, model, pose);
  CHECK((pose.project(lifted) - image).cwiseAbs().maxCoeff() < 1e-9);
  CHECK((pose.depth(lifted) - pose.depth(model)).cwiseAbs().maxCoeff() < 1e-9);
  CHECK_THROWS_AS(lift_to_3d(image.topRows(10), model, pose), Error);
}
