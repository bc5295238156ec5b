#include <catch2/catch.hpp>
#include <random>

#include "facetrack/core/error.hpp"
#include "facetrack/retarget/animation_prior_training.hpp"
#include "facetrack/retarget/avatar.hpp"
#include "facetrack/retarget/key_shapes.hpp"
#include "facetrack/retarget/landmark_model_3d.hpp"
#include "facetrack/retarget/retargeter.hpp"
#include "retarget_fixtures.hpp"
#include "test_data.hpp"

using namespace facetrack;
using namespace facetrack::testing;

namespace {

constexpr double kDegrees = 57.29577951308232;

KeyShapes synthetic_keys(int count = 6) {
  KeyShapes keys;
  keys.neutral = face_points();
  keys.deltas = random_deltas(keys.neutral, count, 21, 1.0);
  for (int k = 0; k < count; ++k) keys.names.push_back("shape" + std::to_string(k));
  return keys;
}

WeakPerspectivePose some_pose(double yaw_degrees = 20) {
  WeakPerspectivePose pose;
  pose.rotation = Eigen::Vector3d(-10, yaw_degrees, 5) / kDegrees;
  pose.scale = 11.0;
  pose.translation = Eigen::Vector2d(320, 240);
  return pose;
}

}  // namespace

TEST_CASE("weak perspective: Euler angles round trip, and the frontal pose is upright") {
  for (const Eigen::Vector3d e : {Eigen::Vector3d(0.3, -0.5, 1.2), Eigen::Vector3d(-1.0, 1.2, -2.5)})
    CHECK((matrix_to_euler(euler_to_matrix(e)) - e).norm() < 1e-12);
  WeakPerspectivePose pose;
  pose.scale = 2;
  Points3D p(2, 3);
  p << 1, 1, 0, 0, 0, 1;  // up and to the subject's left; towards the camera
  const Shape2D s = pose.project(p);
  CHECK(s(0, 0) == Approx(2));            // +x model -> image right
  CHECK(s(0, 1) == Approx(-2));           // +y model (up) -> image up (smaller y)
  CHECK(pose.depth(p)(1) == Approx(-1));  // towards the camera: nearer (smaller camera z)
}

TEST_CASE("weak perspective: a noise-free rigid projection gives back its pose") {
  const Points3D points = face_points();
  const WeakPerspectivePose truth = some_pose(25);
  const Shape2D image = truth.project(points);
  const WeakPerspectivePose start = initial_pose(points, image);
  CHECK(rotation_distance(start.rotation, truth.rotation) < 1e-9);
  CHECK(start.scale == Approx(truth.scale));
  const PoseFitResult fit = fit_pose(points, image, {}, start);
  CHECK(fit.rms < 1e-8);
  CHECK((fit.pose.translation - truth.translation).norm() < 1e-8);
}

TEST_CASE("retargeter: known coefficients and pose from one noise-free frame, cold start") {
  const KeyShapes keys = synthetic_keys();
  Eigen::VectorXd truth(6);
  truth << 0.2, 0.0, 0.7, 1.0, 0.4, 0.05;
  const WeakPerspectivePose pose = some_pose();
  const Shape2D image = pose.project(keys.evaluate(truth));
  RetargetOptions exact;
  // No prior terms (ridge, sparsity, antagonists): the noise-free solution is then exact.
  exact.coefficient_weight = 0;
  exact.sparsity_weight = 0;
  exact.antagonist_weight = 0;
  Retargeter retargeter(keys, exact);
  const RetargetResult r = retargeter.fit(image);
  REQUIRE(r.success);
  INFO(r.message);
  CHECK((r.coefficients - truth).cwiseAbs().maxCoeff() < 1e-4);
  CHECK(rotation_distance(r.pose.rotation, pose.rotation) * kDegrees < 1e-3);
  CHECK(r.pose.scale == Approx(pose.scale).epsilon(1e-5));
  CHECK(r.rms_error < 1e-4);
}

TEST_CASE("retargeter: a sequence with noise, bounds and a prior; the stateless form agrees") {
  const KeyShapes keys = synthetic_keys();
  std::vector<std::string> names = keys.names;
  SyntheticAnimationOptions synthetic;
  synthetic.mean_gap_seconds = 1.0;
  const Eigen::MatrixXd train = synthesize_animation(names, 3000, synthetic);
  AnimationPriorTrainingOptions training;
  training.components = 2;
  training.max_samples = 3000;
  const AnimationPrior prior = train_animation_prior({train}, names, training, "test");
  synthetic.seed = 99;
  const Eigen::MatrixXd truth = synthesize_animation(names, 120, synthetic);

  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0.0, 0.5);
  Retargeter with_prior(keys, RetargetOptions{}, prior);
  Retargeter without(keys, RetargetOptions{});
  double error_with = 0, error_without = 0, worst_pose = 0, mean_pose = 0;
  std::vector<Eigen::VectorXd> history;
  WeakPerspectivePose last;
  for (int t = 0; t < truth.rows(); ++t) {
    WeakPerspectivePose pose = some_pose(20 * std::sin(t * 0.05));
    Shape2D image = pose.project(keys.evaluate(truth.row(t).transpose()));
    for (Eigen::Index i = 0; i < image.size(); ++i) image.data()[i] += noise(rng);
    const RetargetResult a = with_prior.fit(image);
    const RetargetResult b = without.fit(image);
    REQUIRE(a.success);
    REQUIRE(b.success);
    CHECK(a.coefficients.minCoeff() >= 0.0);
    CHECK(a.coefficients.maxCoeff() <= 1.0);
    error_with += (a.coefficients - truth.row(t).transpose()).cwiseAbs().mean();
    error_without += (b.coefficients - truth.row(t).transpose()).cwiseAbs().mean();
    const double pose_error = rotation_distance(a.pose.rotation, pose.rotation) * kDegrees;
    worst_pose = std::max(worst_pose, pose_error);
    mean_pose += pose_error / static_cast<double>(truth.rows());
    // The stateless form with the same history, start and noise gives the same answer.
    const RetargetResult c = with_prior.fit_frame(image, history, t > 0 ? &last : nullptr, a.noise);
    CHECK((c.coefficients - a.coefficients).cwiseAbs().maxCoeff() < 1e-9);
    history.insert(history.begin(), with_prior.solved_coefficients(a.coefficients));
    if (history.size() > 2) history.resize(2);
    last = a.pose;
  }
  error_with /= static_cast<double>(truth.rows());
  error_without /= static_cast<double>(truth.rows());
  CHECK(error_with < 0.05);
  CHECK(error_without < 0.08);
  // These random key shapes include rotation-like motions, which trade off with the pose.
  CHECK(mean_pose < 1.0);
  CHECK(worst_pose < 4.0);
}

TEST_CASE("retargeter: the ridge splits two indistinguishable shapes evenly instead of using both arbitrarily") {
  KeyShapes keys = synthetic_keys(2);
  keys.deltas[1] = keys.deltas[0];  // the landmarks cannot tell them apart
  const WeakPerspectivePose pose = some_pose();
  const Shape2D image = pose.project(keys.neutral + 0.6 * keys.deltas[0]);
  RetargetOptions options;
  options.coefficient_weight = 1.0;
  const RetargetResult r = Retargeter(keys, options).fit(image);
  REQUIRE(r.success);
  CHECK(std::abs(r.coefficients(0) - r.coefficients(1)) < 1e-3);
  // The ridge costs a little of the total (it is small against the landmark residuals).
  CHECK(r.coefficients.sum() == Approx(0.6).margin(0.02));
  options.coefficient_weight = -1;
  CHECK_THROWS_AS(options.validate(), Error);
}

TEST_CASE("retargeter: excluded shapes are 0; a prior over other shapes and bad landmarks are refused") {
  // By default eye gaze and mouthClose are left out.
  KeyShapes keys = synthetic_keys(4);
  keys.names = {"eyeLookUpLeft", "jawOpen", "mouthSmileLeft", "mouthClose"};
  Retargeter retargeter(keys);
  REQUIRE(retargeter.solved() == std::vector<int>{1, 2});
  Eigen::VectorXd truth(4);
  truth << 0.8, 0.5, 0.2, 0.0;
  const Shape2D image = some_pose().project(keys.evaluate(truth));
  const RetargetResult r = retargeter.fit(image);
  REQUIRE(r.success);
  CHECK(r.coefficients(0) == 0.0);
  CHECK(r.coefficients(3) == 0.0);
  const AnimationPrior wrong({"jawOpen"}, 0, Eigen::VectorXd::Ones(1), {Eigen::VectorXd::Zero(1)},
                             {Eigen::MatrixXd::Identity(1, 1)});
  CHECK_THROWS_WITH(Retargeter(keys, RetargetOptions{}, wrong), Catch::Contains("mouthSmileLeft"));
  CHECK_THROWS_AS(retargeter.fit(Shape2D::Zero(10, 2)), Error);
  RetargetOptions bad;
  bad.weights.jaw = 2;
  CHECK_THROWS_AS(Retargeter(keys, bad), Error);
  bad = RetargetOptions{};
  bad.weights.brows = -0.1;
  CHECK_THROWS_AS(Retargeter(keys, bad), Error);
  bad = RetargetOptions{};
  bad.weights.lips = 1.5;
  CHECK_THROWS_AS(Retargeter(keys, bad), Error);
}

TEST_CASE("retargeter: landmark weights by region") {
  const Eigen::VectorXd w = RegionWeights{0.17, 0.33, 0.65}.per_landmark();
  REQUIRE(w.size() == 68);
  for (int i = 0; i < 68; ++i) {
    const double expected = i < 17 ? 0.17 : i < 27 ? 0.33 : i < 48 ? 1.0 : 0.65;  // jaw, brows, nose and eyes, lips
    CHECK(w(i) == expected);
  }
  CHECK(RegionWeights{}.per_landmark() == Eigen::VectorXd::Ones(68));
  LandmarkFitOptions fit;
  fit.weights.brows = 2;
  CHECK_THROWS_AS(fit.validate(), Error);
}

TEST_CASE("3D landmark model: a synthetic identity's depth is recovered from its projection", "[shared]") {
  FACETRACK_REQUIRE_SHARED(root, "avatars/ict-face");
  const LandmarkModel3D model =
      LandmarkModel3D::load(root / "ibug68_mean_neutral.txt", root / "ibug68_identity_basis.txt");
  REQUIRE(model.num_modes() == 100);
  std::mt19937 rng(2);
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::VectorXd identity(100);
  for (int k = 0; k < 100; ++k) identity(k) = g(rng);
  const Points3D truth = model.instance(identity);
  const WeakPerspectivePose pose = some_pose(10);
  Shape2D image = pose.project(truth);
  for (Eigen::Index i = 0; i < image.size(); ++i) image.data()[i] += 0.5 * g(rng);
  const LandmarkFit fit = model.fit(image);
  // Depth relative to the face, against the mean shape's as the baseline: a near-frontal view
  // shows little of the depth, so the MAP estimate is only part of the way from the mean.
  auto depth_error = [&](const Points3D& shape) {
    const Eigen::VectorXd a = shape.col(2).array() - shape.col(2).mean();
    const Eigen::VectorXd b = truth.col(2).array() - truth.col(2).mean();
    return std::sqrt((a - b).squaredNorm() / 68.0);
  };
  CHECK(depth_error(fit.shape) < 0.85 * depth_error(model.mean()));
  CHECK(rotation_distance(fit.pose.rotation, pose.rotation) * kDegrees < 2.0);
  CHECK(fit.residual < 0.02);
}

TEST_CASE("neutral frame: the frontal, expressionless frame is chosen", "[shared]") {
  FACETRACK_REQUIRE_SHARED(root, "avatars/ict-face");
  const Avatar avatar = load_avatar(root / "ict-face.glb");
  const LandmarkModel3D model =
      LandmarkModel3D::load(root / "ibug68_mean_neutral.txt", root / "ibug68_identity_basis.txt");
  std::vector<FrameResult> frames;
  for (int t = 0; t < 12; ++t) {
    FrameResult f;
    f.frame = t;
    f.timestamp = t * 0.5;
    f.success = t != 3;
    f.confidence = t == 9 ? 0.1 : 0.9;  // frame 9: neutral but unconfident
    Eigen::VectorXd b = Eigen::VectorXd::Zero(avatar.num_blendshapes());
    if (t % 3 == 1) b(avatar.find("jawOpen")) = 0.5;
    if (t % 3 == 2) b(avatar.find("mouthSmileLeft")) = 0.8;
    const WeakPerspectivePose pose = some_pose(t == 6 || t == 9 ? 2.0 : 25.0);
    if (f.success) f.shape = pose.project(avatar.landmarks(b));
    frames.push_back(f);
  }
  const NeutralFrameChoice choice = choose_neutral_frame(frames, model);
  CHECK(choice.frame == 6);
  CHECK(choice.candidates > 0);
  // Fitting one candidate or every one with the identity model chooses the same frame: the
  // mean face's score ranks the frames as the fit's does here.
  for (int fitted : {1, 1000}) {
    NeutralFrameOptions options;
    options.fitted_candidates = fitted;
    CHECK(choose_neutral_frame(frames, model, options).frame == 6);
  }
  NeutralFrameOptions none;
  none.fitted_candidates = 0;
  CHECK_THROWS_AS(none.validate(), Error);
  for (auto& f : frames) f.success = false;
  CHECK_THROWS_AS(choose_neutral_frame(frames, model), Error);
}
