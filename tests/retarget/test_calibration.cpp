// The animation on faces it has never seen: the synthetic sequences with known truth, the
// neutral calibration, the solve's prior terms (sparsity, antagonists, the measured noise) and
// the live calibration of SequenceRetargeter.

#include <catch2/catch.hpp>
#include <Eigen/Geometry>
#include <numeric>
#include <random>

#include "facetrack/core/error.hpp"
#include "facetrack/core/geometry.hpp"
#include "facetrack/retarget/neutral_calibration.hpp"
#include "facetrack/retarget/sequence_retargeter.hpp"
#include "facetrack/retarget/synthetic_sequence.hpp"
#include "retarget_fixtures.hpp"
#include "test_data.hpp"

using namespace facetrack;
using namespace facetrack::testing;

namespace {

// The error of a K0 against the true neutral face: frontal projections aligned by a similarity,
// RMS over the points, as a fraction of the inter-ocular distance.
double neutral_error(const Points3D& estimate, const Points3D& truth) {
  const Shape2D a = estimate.leftCols(2), b = truth.leftCols(2);
  const Shape2D aligned = align_similarity(a, b).apply(a);
  return std::sqrt((aligned - b).rowwise().squaredNorm().mean()) / (b.row(36) - b.row(45)).norm();
}

struct IctScene {
  Avatar avatar;
  LandmarkModel3D model;
};

std::optional<IctScene> ict_scene() {
  const auto folder = shared_data("avatars/ict-face");
  if (!folder) return std::nullopt;
  return IctScene{load_avatar(*folder / "ict-face.glb"),
                  LandmarkModel3D::load(*folder / "ibug68_mean_neutral.txt", *folder / "ibug68_identity_basis.txt")};
}

// An avatar that is only its 68 landmarks, with a few random blendshapes.
Avatar landmark_avatar(const std::vector<std::string>& names) {
  const Points3D neutral = face_points();
  std::vector<int> landmarks(68);
  std::iota(landmarks.begin(), landmarks.end(), 0);
  return Avatar(neutral, random_deltas(neutral, static_cast<int>(names.size()), 7, 1.0), names,
                landmark_triangulation(neutral), landmarks, "synthetic");
}

}  // namespace

TEST_CASE("synthetic sequence: the truth it reports is what its landmarks show", "[shared]") {
  const auto scene = ict_scene();
  if (!scene) return;
  SyntheticSequenceOptions o;
  o.frames = 60;
  o.noise = 0;
  const SyntheticSequence s = make_synthetic_sequence(scene->avatar, scene->model, o);
  REQUIRE(s.frames.size() == 60);
  REQUIRE(s.coefficients.rows() == 60);
  for (int t : {0, 31, 59}) {
    const Shape2D expected =
        s.poses[static_cast<std::size_t>(t)].project(scene->avatar.landmarks(s.coefficients.row(t).transpose()));
    CHECK((s.frames[static_cast<std::size_t>(t)].shape - expected).cwiseAbs().maxCoeff() < 1e-9);
  }
  // The still shapes are 0, and the face has the asked size.
  CHECK(s.coefficients.col(scene->avatar.find("mouthClose")).cwiseAbs().maxCoeff() == 0.0);
  CHECK(s.coefficients.col(scene->avatar.find("eyeLookInLeft")).cwiseAbs().maxCoeff() == 0.0);
  const Shape2D frontal = s.poses[0].project(s.user_neutral);
  CHECK((frontal.row(36) - frontal.row(45)).norm() == Approx(70.0 / std::cos(s.poses[0].rotation.y())).epsilon(0.3));
  // Another identity has another neutral face; the per-person offset is the same in every frame.
  o.identity = SyntheticIdentity::Random;
  o.person_offset = 1.0;
  const SyntheticSequence other = make_synthetic_sequence(scene->avatar, scene->model, o);
  CHECK((other.user_neutral - s.user_neutral).cwiseAbs().maxCoeff() > 0.05);
  const Shape2D offset0 =
      other.frames[0].shape -
      other.poses[0].project(other.user_neutral + (scene->avatar.landmarks(other.coefficients.row(0).transpose()) -
                                                   scene->avatar.landmark_neutral()));
  const Shape2D offset9 =
      other.frames[9].shape -
      other.poses[9].project(other.user_neutral + (scene->avatar.landmarks(other.coefficients.row(9).transpose()) -
                                                   scene->avatar.landmark_neutral()));
  CHECK((offset0 - offset9).cwiseAbs().maxCoeff() < 1e-9);
  CHECK(offset0.cwiseAbs().maxCoeff() > 0.5);
}

TEST_CASE("neutral calibration: the residual step recovers a 3D neutral seen from several poses") {
  // Frames of the true neutral face under different rotations, retargeted with key shapes of a
  // wrong K0 (all coefficients 0): the residual step puts every point back, depth included.
  const Avatar avatar = landmark_avatar({"a", "b"});
  const Points3D truth = avatar.landmark_neutral();
  Points3D wrong = truth;
  std::mt19937 rng(3);
  std::normal_distribution<double> error(0.0, 0.1);
  for (Eigen::Index i = 0; i < wrong.size(); ++i) wrong.data()[i] += error(rng);
  const KeyShapes keys = make_key_shapes(avatar, wrong);
  std::vector<CalibrationFrame> frames;
  for (int k = 0; k < 12; ++k) {
    WeakPerspectivePose pose;
    pose.rotation = Eigen::Vector3d(0.2 * std::sin(k), 0.3 * std::cos(1.3 * k), 0.05 * k - 0.3);
    pose.scale = 10;
    pose.translation = Eigen::Vector2d(300 + k, 200 - k);
    frames.push_back({k, pose.project(truth), pose, Eigen::VectorXd::Zero(2)});
  }
  NeutralCalibrationOptions options;
  options.neutral_share = 1.0;
  options.prior_frames = 1e-3;
  const NeutralCalibration c = update_neutral(frames, keys, options);
  CHECK((c.neutral - truth).cwiseAbs().maxCoeff() < 2e-3);
  CHECK(c.frames.size() == 12);
  // Half of the frames: those whose fitted expression is smallest.
  frames[3].coefficients << 0.9, 0.0;
  options.neutral_share = 0.5;
  const NeutralCalibration half = update_neutral(frames, keys, options);
  CHECK(half.frames.size() == 6);
  CHECK(std::find(half.frames.begin(), half.frames.end(), 3) == half.frames.end());
  CHECK_THROWS_AS(update_neutral({}, keys, options), Error);
  options.neutral_share = 0;
  CHECK_THROWS_AS(options.validate(), Error);
  options.neutral_share = 0.5;
  options.max_frames = 0;
  CHECK_THROWS_AS(options.validate(), Error);
  options.max_frames = 90;
  options.fit_alternations = 0;
  options.fit_joint_iterations = 0;  // a fit with neither step
  CHECK_THROWS_AS(options.validate(), Error);
  options.fit_joint_iterations = 1;
  CHECK_NOTHROW(options.validate());
}

TEST_CASE("neutral calibration: a shape that follows the head's turn is put back into K0's depth") {
  // K0 has the chin too far forward. Frames of the true neutral face nodding up and down, each
  // fitted (pose fixed) by the key shapes of that K0: a "jaw" shape that moves the chin down
  // takes up what the wrong depth shows, rising and falling with the nod. Step 3b gives that
  // motion to step 4, which moves the chin back; without it the chin's depth stays wrong.
  const Points3D truth = face_points();
  Points3D jaw = Points3D::Zero(68, 3);
  for (int p = 4; p <= 12; ++p) jaw(p, 1) = -0.5;
  std::vector<int> landmarks(68);
  std::iota(landmarks.begin(), landmarks.end(), 0);
  const Avatar avatar(truth, {jaw}, {"jaw"}, landmark_triangulation(truth), landmarks, "synthetic");
  Points3D wrong = truth;
  for (int p = 4; p <= 12; ++p) wrong(p, 2) += 0.6;
  const KeyShapes keys = make_key_shapes(avatar, wrong);
  std::vector<CalibrationFrame> frames;
  for (int k = 0; k < 24; ++k) {
    WeakPerspectivePose pose;
    pose.rotation = Eigen::Vector3d(0.25 * std::sin(0.7 * k), 0.1 * std::cos(1.1 * k), 0.0);
    pose.scale = 10;
    pose.translation = Eigen::Vector2d(300, 200);
    const Shape2D shape = pose.project(truth);
    // The coefficient that best explains the frame with K0's key shapes (least squares).
    const Shape2D base = pose.project(keys.neutral), moved = pose.project(keys.evaluate(Eigen::VectorXd::Ones(1)));
    const Eigen::VectorXd direction = (moved - base).reshaped(), residual = (shape - base).reshaped();
    frames.push_back({k, shape, pose, Eigen::VectorXd::Constant(1, direction.dot(residual) / direction.squaredNorm())});
  }
  Eigen::VectorXd nod(24), fitted(24);
  for (std::size_t k = 0; k < frames.size(); ++k) {
    nod(static_cast<Eigen::Index>(k)) = frames[k].pose.rotation.x();
    fitted(static_cast<Eigen::Index>(k)) = frames[k].coefficients(0);
  }
  nod.array() -= nod.mean();
  fitted.array() -= fitted.mean();
  REQUIRE(std::abs(nod.dot(fitted)) > 0.9 * nod.norm() * fitted.norm());  // the jaw follows the nod
  NeutralCalibrationOptions options;
  options.neutral_share = 1.0;
  options.rest_levels = false;
  options.prior_frames = 1e-3;
  const auto chin_depth_error = [&](const NeutralCalibration& c) {
    return (c.neutral.col(2).segment(4, 9) - truth.col(2).segment(4, 9)).cwiseAbs().mean();
  };
  const double with_trends = chin_depth_error(update_neutral(frames, keys, options));
  options.turn_trends = false;
  const double without = chin_depth_error(update_neutral(frames, keys, options));
  CHECK(without > 0.3);
  CHECK(with_trends < 0.1);
}

namespace {

// The K0 errors (single frame, calibrated) on the first 5 s of synthetic sequences, averaged
// over three seeds.
std::pair<double, double> calibration_errors(const IctScene& scene, SyntheticSequenceOptions o) {
  double single = 0, calibrated = 0;
  for (unsigned seed : {11u, 12u, 13u}) {
    o.frames = 150;  // the first 5 s (the live calibration window)
    o.seed = seed;
    const SyntheticSequence s = make_synthetic_sequence(scene.avatar, scene.model, o);
    const NeutralFrameChoice choice = choose_neutral_frame(s.frames, scene.model);
    NeutralFrameOptions fit_every_candidate;
    fit_every_candidate.fitted_candidates = 1000;
    CHECK(choose_neutral_frame(s.frames, scene.model, fit_every_candidate).index == choice.index);
    const Points3D start = lift_to_3d(s.frames[choice.index].shape, choice.fit.shape, choice.fit.pose);
    std::vector<FrameResult> candidates;
    for (std::size_t i : choice.candidate_indices) candidates.push_back(s.frames[i]);
    const NeutralCalibration c =
        calibrate_neutral(candidates, scene.avatar, start, RetargetOptions{}, KeyShapeOptions{});
    CHECK(c.rounds == NeutralCalibrationOptions{}.rounds);
    NeutralCalibrationOptions thinned;
    thinned.max_frames = 6;  // of some 30 candidates
    CHECK(calibrate_neutral(candidates, scene.avatar, start, RetargetOptions{}, KeyShapeOptions{}, thinned)
              .candidates <= 6);
    single += neutral_error(start, s.user_neutral) / 3;
    calibrated += neutral_error(c.neutral, s.user_neutral) / 3;
  }
  return {single, calibrated};
}

}  // namespace

TEST_CASE("neutral calibration: many frames give a better K0 than the best single one", "[shared]") {
  const auto scene = ict_scene();
  if (!scene) return;
  SyntheticSequenceOptions resting;
  resting.noise = 1.0;
  resting.still_prefixes = {"brow", "cheek", "eye", "jaw", "mouth", "nose"};  // every shape at rest
  const auto [single_rest, calibrated_rest] = calibration_errors(*scene, resting);
  INFO("a face at rest, 1 px noise: K0 error single frame " << 100 * single_rest << "%, calibrated "
                                                            << 100 * calibrated_rest << "%");
  CHECK(calibrated_rest < 0.5 * single_rest);  // the frames' noise averages out
  SyntheticSequenceOptions busy;               // many shapes moving at once, all the time
  busy.noise = 0.5;
  const auto [single_busy, calibrated_busy] = calibration_errors(*scene, busy);
  INFO("a busy face, 0.5 px noise: K0 error single frame " << 100 * single_busy << "%, calibrated "
                                                           << 100 * calibrated_busy << "%");
  CHECK(calibrated_busy < single_busy);
}

TEST_CASE("retargeter: antagonist pairs are matched by name and side") {
  const std::vector<std::string> names = {"eyeWideLeft", "eyeSquintLeft", "eyeSquintRight", "jawLeft",
                                          "jawRight",    "browInnerUp",   "browDownLeft"};
  const Avatar avatar = landmark_avatar(names);
  const Retargeter r(make_key_shapes(avatar, avatar.landmark_neutral()), RetargetOptions{});
  auto paired = [&](const std::string& a, const std::string& b) {
    const auto ia = std::find(names.begin(), names.end(), a) - names.begin();
    const auto ib = std::find(names.begin(), names.end(), b) - names.begin();
    const std::pair<int, int> p(static_cast<int>(std::min(ia, ib)), static_cast<int>(std::max(ia, ib)));
    return std::find(r.antagonist_pairs().begin(), r.antagonist_pairs().end(), p) != r.antagonist_pairs().end();
  };
  CHECK(paired("eyeWideLeft", "eyeSquintLeft"));
  CHECK_FALSE(paired("eyeWideLeft", "eyeSquintRight"));  // another side
  CHECK(paired("jawLeft", "jawRight"));
  CHECK(paired("browDownLeft", "browInnerUp"));  // unsided against sided
  CHECK(r.antagonist_pairs().size() == 3);
}

TEST_CASE("retargeter: the sparsity term keeps a face at rest at 0 under landmark noise; the noise is measured") {
  const Avatar avatar = landmark_avatar({"a", "b", "c", "d", "e", "f"});
  const KeyShapes keys = make_key_shapes(avatar, avatar.landmark_neutral());
  RetargetOptions sparse, plain;
  plain.sparsity_weight = 0;
  plain.antagonist_weight = 0;
  Retargeter with(keys, sparse), without(keys, plain);
  WeakPerspectivePose pose;
  pose.scale = 7.0;  // about 50 px between the outer eye corners
  pose.translation = Eigen::Vector2d(320, 240);
  const double iod = pose.scale * (keys.neutral.row(36) - keys.neutral.row(45)).norm();
  std::mt19937 rng(5);
  const double sigma = 0.8;  // pixels
  std::normal_distribution<double> noise(0.0, sigma);
  double mean_with = 0, mean_without = 0;
  int zeros = 0;
  const int frames = 120;
  for (int t = 0; t < frames; ++t) {
    Shape2D image = pose.project(keys.neutral);
    for (Eigen::Index i = 0; i < image.size(); ++i) image.data()[i] += noise(rng);
    const RetargetResult a = with.fit(image), b = without.fit(image);
    REQUIRE(a.success);
    REQUIRE(b.success);
    mean_with += a.coefficients.mean() / frames;
    mean_without += b.coefficients.mean() / frames;
    zeros += static_cast<int>((a.coefficients.array() < 1e-6).count());
  }
  INFO("mean coefficient with sparsity " << mean_with << ", without " << mean_without);
  CHECK(mean_with < 0.5 * mean_without);
  CHECK(zeros > 0.5 * 6 * frames);
  // The measured noise, in reference pixels (a face 100 px between the eyes), is the landmarks'.
  const double expected = sigma * sparse.reference_inter_ocular / iod;
  CHECK(with.noise() == Approx(expected).epsilon(0.3));
}

TEST_CASE("retargeter: a first frame that K0 fits exactly does not set the noise to 0") {
  // The live calibration's provisional K0 is the first frame's own landmarks. Its residual is 0;
  // the noise estimate must not follow it down, or the prior terms vanish and the next frames'
  // noise moves every shape.
  const Avatar avatar = landmark_avatar({"a", "b", "c", "d", "e", "f"});
  const KeyShapes keys = make_key_shapes(avatar, avatar.landmark_neutral());
  WeakPerspectivePose pose;
  pose.scale = 7.0;
  pose.translation = Eigen::Vector2d(320, 240);
  std::mt19937 rng(8);
  std::normal_distribution<double> noise(0.0, 0.8);
  std::vector<Shape2D> noisy;
  for (int t = 0; t < 30; ++t) {
    Shape2D image = pose.project(keys.neutral);
    for (Eigen::Index i = 0; i < image.size(); ++i) image.data()[i] += noise(rng);
    noisy.push_back(image);
  }
  const auto mean_coefficient = [&](Retargeter& r) {
    double mean = 0;
    for (const Shape2D& image : noisy) mean += r.fit(image).coefficients.mean() / static_cast<double>(noisy.size());
    return mean;
  };
  Retargeter exact_first(keys, RetargetOptions{}), noisy_only(keys, RetargetOptions{});
  REQUIRE(exact_first.fit(pose.project(keys.neutral)).success);
  CHECK(exact_first.noise() > 0.5 * RetargetOptions{}.reference_noise);
  const double after_exact = mean_coefficient(exact_first), alone = mean_coefficient(noisy_only);
  INFO("mean coefficient after an exact first frame " << after_exact << ", without it " << alone);
  CHECK(after_exact < 1.5 * alone + 1e-3);
}

TEST_CASE("sequence retargeter, live: coefficients from the first tracked frame; K0 refined, and again on request") {
  const Avatar avatar = landmark_avatar({"a", "b", "c", "d"});
  Eigen::MatrixXd basis = Eigen::MatrixXd::Zero(204, 1);
  for (int i = 0; i < 68; ++i) basis(3 * i + 2, 0) = 0.05;
  const LandmarkModel3D model(avatar.landmark_neutral(), basis);
  SequenceRetargetOptions options;
  options.mode = CalibrationMode::Live;
  options.refine_in_background = false;  // reproducible
  options.live_window_seconds = 2.0;
  SequenceRetargeter retargeter(avatar, model, AnimationPrior(), options);
  WeakPerspectivePose pose;
  pose.scale = 10;
  pose.translation = Eigen::Vector2d(200, 200);
  auto frame = [&](int t, bool tracked) {
    FrameResult f;
    f.frame = t;
    f.timestamp = t / 10.0;
    f.success = tracked;
    f.confidence = 0.9;
    Eigen::VectorXd b = Eigen::VectorXd::Zero(4);
    b(0) = 0.3 + 0.3 * std::sin(0.4 * t);
    if (tracked) f.shape = pose.project(avatar.landmarks(b));
    return f;
  };
  // An untracked first frame comes straight back, without coefficients.
  const auto lost = retargeter.push(frame(0, false));
  REQUIRE(lost.size() == 1);
  CHECK(lost[0].coefficients.empty());
  const auto first = retargeter.push(frame(1, true));
  REQUIRE(first.size() == 1);
  CHECK(first[0].coefficients.size() == 4);
  CHECK_THAT(retargeter.calibration_report(), Catch::Contains("provisional"));
  for (int t = 2; t < 40; ++t) REQUIRE(retargeter.push(frame(t, true)).size() == 1);
  const int refined = retargeter.statistics().calibrations;
  CHECK(refined > 2);  // the provisional K0 and refinements every 0.5 s of the 2 s window
  CHECK_THAT(retargeter.calibration_report(), Catch::Contains("of the calibration window"));
  for (int t = 40; t < 50; ++t) retargeter.push(frame(t, true));
  CHECK(retargeter.statistics().calibrations == refined);  // the window is over
  retargeter.recalibrate();
  for (int t = 50; t < 80; ++t) retargeter.push(frame(t, true));
  CHECK(retargeter.statistics().calibrations > refined);
  CHECK(retargeter.finish().empty());
}

TEST_CASE("distance from the 3D landmark model: the model's faces are near it, a stylised face is not; the "
          "sequence retargeter chooses the key shapes by it",
          "[shared]") {
  const auto scene = ict_scene();
  if (!scene) return;
  const LandmarkModel3D& model = scene->model;
  CHECK(distance_from_model(model, model.mean()).residual < 1e-6);
  CHECK(distance_from_model(model, model.mean()).scale == Approx(1.0));
  // A similarity of a face is the same face, at another size.
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(0.4, Eigen::Vector3d(0.2, 1.0, 0.1).normalized()).toRotationMatrix();
  const Points3D moved = ((2.5 * turn * model.mean().transpose()).colwise() + Eigen::Vector3d(3, -1, 7)).transpose();
  CHECK(distance_from_model(model, moved).residual < 1e-6);
  CHECK(distance_from_model(model, moved).scale == Approx(1 / 2.5));
  // Other people: unit-variance identity coefficients.
  std::mt19937 rng(5);
  std::normal_distribution<double> unit(0.0, 1.0);
  double largest = 0;
  for (int i = 0; i < 20; ++i) {
    Eigen::VectorXd identity(model.num_modes());
    for (Eigen::Index k = 0; k < identity.size(); ++k) identity(k) = unit(rng);
    largest = std::max(largest, distance_from_model(model, model.instance(identity)).residual);
  }
  // A cartoon: eyes twice as large about their centres, the mouth half as wide.
  Points3D cartoon = model.mean();
  auto scale_about_centre = [&](int first, int last, double sx, double sy) {
    const Eigen::RowVector3d centre = cartoon.middleRows(first, last - first + 1).colwise().mean();
    for (int i = first; i <= last; ++i) {
      cartoon(i, 0) = centre(0) + sx * (cartoon(i, 0) - centre(0));
      cartoon(i, 1) = centre(1) + sy * (cartoon(i, 1) - centre(1));
    }
  };
  scale_about_centre(36, 41, 2.0, 2.0);
  scale_about_centre(42, 47, 2.0, 2.0);
  scale_about_centre(48, 67, 0.5, 1.0);
  const double cartoon_distance = distance_from_model(model, cartoon).residual;
  CAPTURE(largest, cartoon_distance);
  const SequenceRetargetOptions defaults;
  CHECK(largest < defaults.max_model_distance);
  CHECK(cartoon_distance > defaults.max_model_distance);

  // The ICT avatar with its own model: displacements; the same avatar's landmarks in other units,
  // or a cartoon, deformation transfer; and as given when the choice is off.
  CHECK(key_shape_options_for(defaults, scene->avatar, model).expressions == ExpressionTransfer::Displacement);
  auto avatar_with_neutral = [&](const Points3D& neutral) {
    std::vector<Points3D> deltas;
    for (int j = 0; j < scene->avatar.num_blendshapes(); ++j) deltas.push_back(scene->avatar.landmark_delta(j));
    std::vector<int> landmarks(68);
    std::iota(landmarks.begin(), landmarks.end(), 0);
    return Avatar(neutral, deltas, scene->avatar.names(), {}, landmarks, "test");
  };
  CHECK(key_shape_options_for(defaults, avatar_with_neutral(scene->avatar.landmark_neutral() * 100.0), model)
            .expressions == ExpressionTransfer::Deformation);
  CHECK(key_shape_options_for(defaults, avatar_with_neutral(cartoon), model).expressions ==
        ExpressionTransfer::Deformation);
  SequenceRetargetOptions fixed;
  fixed.choose_expression_transfer = false;  // as given: the paper's deformation transfer by default
  CHECK(key_shape_options_for(fixed, scene->avatar, model).expressions == ExpressionTransfer::Deformation);
}
