// Landmarks in a still image (ImageAligner): detect, place, refine the start, fit; which
// detections are accepted; and the profile refit's options.

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <functional>

#include "facetrack/core/error.hpp"
#include "facetrack/core/evaluation.hpp"
#include "facetrack/core/landmarks.hpp"
#include "facetrack/track/image_aligner.hpp"
#include "facetrack/track/tracker.hpp"
#include "track_photo.hpp"

using namespace facetrack;
using namespace facetrack::testing;

TEST_CASE("image aligner: the landmarks of a frontal photo, with the default fit", "[shared]") {
  const auto photo = frontal_photo();
  if (!photo) return;
  ImageAligner aligner(shipped_model());
  const ImageAlignment alignment = aligner.align(photo->gray);
  INFO(alignment.fit.reason);
  REQUIRE(alignment.found);
  // The profile refit takes over only for a head turned beyond its yaw (this photo's is near it),
  // and only when it is the surer fit (refit_turned_head; the tracker's test has a photo of each).
  const double yaw = std::abs(head_pose_estimator(shipped_model()).estimate(alignment.fit.shape).rotation.y());
  INFO("yaw " << yaw * 57.29577951308232 << " degrees");
  if (alignment.view != FaceView::Frontal) CHECK(yaw * 57.29577951308232 >= ProfileRefitOptions{}.min_yaw_degrees);
  CHECK(alignment.fit.status != FitStatus::BadStart);
  CHECK(alignment.fit.status != FitStatus::Diverged);
  CHECK(alignment.fit.confidence > 0.0);
  CHECK(inter_ocular_nme(alignment.fit.shape, photo->truth) < 0.06);
  const Eigen::RowVector2d centre = photo->truth.colwise().mean();
  CHECK(alignment.detection.box.contains(cv::Point2d(centre.x(), centre.y())));
  // The same fit from the same box: align_in_box is what align does with the detector's box
  // (before the mirrored fit, which align adds).
  MirroredFitOptions once;
  once.enabled = false;
  ImageAligner single(shipped_model(), {}, {}, {}, {}, once);
  const ImageAlignment unmirrored = single.align(photo->gray);
  CHECK_FALSE(unmirrored.mirrored_fit_averaged);
  const ImageAlignment in_box = single.align_in_box(photo->gray, unmirrored.detection);
  CHECK(in_box.fit.shape == unmirrored.fit.shape);
  // The plain CLM fits too, a little less well than the default clm+aam (docs/results.md).
  FitOptions clm;
  clm.method = FitMethod::Clm;
  const ImageAlignment plain = ImageAligner(shipped_model(), clm).align(photo->gray);
  REQUIRE(plain.found);
  CHECK(inter_ocular_nme(plain.fit.shape, photo->truth) < 0.08);
}

// fit_detected_face with fits whose confidences the test sets by the box's source: which box
// wins, and how many fits it took.
struct ScriptedFits {
  double upright = 0.0, rotated = 0.0, hog = 0.0, padded = 0.0;
  int calls = 0;
  FitResult operator()(const FaceDetection& detection) {
    ++calls;
    FitResult fit;
    fit.confidence = detection.rotation != 0.0                           ? rotated
                     : detection.source == FaceDetection::Source::Hog    ? hog
                     : detection.source == FaceDetection::Source::Padded ? padded
                                                                         : upright;
    return fit;
  }
};

double confidence_of(const FitResult& fit) {
  return fit.confidence;
}

// What fit_detected_face chose with these scripted fits: whether a fit, its confidence, and how
// many boxes it fitted.
struct ScriptedChoice {
  bool found = false;
  double confidence = 0.0;
  int fits = 0;
};
ScriptedChoice choose(FaceDetector& detector, const cv::Mat& gray, ScriptedFits fits) {
  const auto fit = fit_detected_face(detector, gray, std::ref(fits), confidence_of);
  return {fit.has_value(), fit ? fit->confidence : 0.0, fits.calls};
}

// The fallback boxes that are not over one of the upright boxes (those fit_detected_face fits).
std::vector<FaceDetection> elsewhere(const std::vector<FaceDetection>& fallbacks,
                                     const std::vector<FaceDetection>& upright) {
  std::vector<FaceDetection> out;
  for (const FaceDetection& f : fallbacks)
    if (std::none_of(upright.begin(), upright.end(),
                     [&](const FaceDetection& u) { return box_overlap(u.box, f.box) > 0.5; }))
      out.push_back(f);
  return out;
}

TEST_CASE("fit_detected_face: a sure upright fit at once; a doubted one looks further", "[shared]") {
  // A training photo where the frontal cascade boxes the nose and mouth and misses the face, which
  // dlib's HOG detector finds.
  const auto photo = shared_photo("afw_281972218_1");
  if (!photo) return;
  FaceDetector detector;
  const std::vector<FaceDetection> upright = detector.detect_upright(photo->gray);
  const std::vector<FaceDetection> others = elsewhere(detector.detect_fallbacks(photo->gray), upright);
  REQUIRE_FALSE(upright.empty());
  const auto hog = std::find_if(others.begin(), others.end(),
                                [](const FaceDetection& d) { return d.source == FaceDetection::Source::Hog; });
  REQUIRE(hog != others.end());
  const int fits_to_hog = static_cast<int>(upright.size()) + static_cast<int>(hog - others.begin()) + 1;

  SECTION("a sure upright fit is taken, after one fit") {
    const ScriptedChoice chosen = choose(detector, photo->gray, {0.05, 0.05, 0.05, 0.05});
    CHECK(chosen.confidence == 0.05);
    CHECK(chosen.fits == 1);
  }
  SECTION("doubted upright fits: every upright box, then the fallbacks up to a sure fit") {
    const ScriptedChoice chosen = choose(detector, photo->gray, {0.005, 0.0, 0.03, 0.0});
    CHECK(chosen.confidence == 0.03);
    CHECK(chosen.fits == fits_to_hog);
  }
  SECTION("nothing sure: the most confident fit kept, never an unsure rotated or padded one") {
    const ScriptedChoice chosen = choose(detector, photo->gray, {0.005, 0.009, 0.004, 0.008});
    CHECK(chosen.confidence == 0.005);
    CHECK(chosen.fits == static_cast<int>(upright.size() + others.size()));
  }
  SECTION("upright_min_confidence 0: the first upright box as it is") {
    FaceDetectorOptions options;
    options.upright_min_confidence = 0.0;
    FaceDetector trusting(options);
    const ScriptedChoice chosen = choose(trusting, photo->gray, {0.001, 0.05, 0.05, 0.05});
    CHECK(chosen.confidence == 0.001);
    CHECK(chosen.fits == 1);
  }
  SECTION("no box at all: no face") {
    const cv::Mat blank(photo->gray.size(), CV_8U, cv::Scalar(128));
    const ScriptedChoice chosen = choose(detector, blank, {0.05, 0.05, 0.05, 0.05});
    CHECK_FALSE(chosen.found);
    CHECK(chosen.fits == 0);
  }
}

TEST_CASE("fit_detected_face: a fallback box over a doubted upright box is the same face, not fitted again",
          "[shared]") {
  // On the frontal photo dlib's detector boxes the face the frontal cascade boxed.
  const auto photo = frontal_photo();
  if (!photo) return;
  FaceDetector detector;
  const std::vector<FaceDetection> upright = detector.detect_upright(photo->gray);
  const std::vector<FaceDetection> fallbacks = detector.detect_fallbacks(photo->gray);
  const std::vector<FaceDetection> others = elsewhere(fallbacks, upright);
  REQUIRE(others.size() < fallbacks.size());
  const ScriptedChoice chosen = choose(detector, photo->gray, {0.005, 0.03, 0.03, 0.03});
  REQUIRE(chosen.found);
  if (others.empty()) CHECK(chosen.confidence == 0.005);  // the upright fit stands for the face
  CHECK(chosen.fits <= static_cast<int>(upright.size() + others.size()));
  CHECK(box_overlap(cv::Rect2d(0, 0, 10, 10), cv::Rect2d(5, 0, 10, 10)) == Approx(1.0 / 3.0));
  CHECK(box_overlap(cv::Rect2d(0, 0, 10, 10), cv::Rect2d(20, 0, 10, 10)) == 0.0);
}

TEST_CASE("image aligner: a false upright box is doubted and the face found by the fallbacks", "[shared]") {
  // A training photo where the frontal cascade boxes a nose and misses the face around it. Its
  // fit there is unsure: under the default doubt (0.01) with the shipped model before session 15,
  // 0.0108 with the one retrained then, which the default now keeps (docs/results.md, "The
  // labels' offset under mirroring"), 0.0122 with the one of session 19 (the fitted shape among
  // the texture regressor's features); a doubt at 0.013 is what this test asks of the mechanism.
  // The box is chosen by its fit's confidence before the fine texture step, which moves this fit
  // to where it is surer (0.015), so `before` is measured without the step.
  const auto photo = shared_photo("afw_281972218_1");
  if (!photo) return;
  FaceDetectorOptions trusting;
  trusting.upright_min_confidence = 0.0;  // as before: the upright box taken as it is
  FineTextureStepOptions no_step;
  no_step.enabled = false;
  const ImageAlignment before = ImageAligner(shipped_model(), {}, trusting, {}, {}, {}, no_step).align(photo->gray);
  REQUIRE(before.found);
  INFO("the first upright box's fit: confidence " << before.fit.confidence);
  FaceDetectorOptions doubting;
  doubting.upright_min_confidence = 0.013;
  CHECK(before.fit.confidence < doubting.upright_min_confidence);
  CHECK(inter_ocular_nme(before.fit.shape, photo->truth) > 0.3);
  ImageAligner aligner(shipped_model(), {}, doubting);
  const ImageAlignment now = aligner.align(photo->gray);
  REQUIRE(now.found);
  CHECK(now.boxes_fitted > 1);
  CHECK(now.fit.confidence >= doubting.upright_min_confidence);
  CHECK(inter_ocular_nme(now.fit.shape, photo->truth) < 0.08);
}

TEST_CASE("image aligner: the mirrored fit is the mean of the photo's fit and its mirror image's", "[shared]") {
  const auto photo = frontal_photo();
  if (!photo) return;
  const FaceModel& model = shipped_model();
  // The shipped model's photos are labelled about a pixel right of their content (ft-train
  // measured 1.03 px; docs/results.md), and its fits with them.
  CHECK(model.label_x_offset > 0.5);
  CHECK(model.label_x_offset < 1.5);
  MirroredFitOptions options;
  options.enabled = false;
  const ImageAlignment own = ImageAligner(model, {}, {}, {}, {}, options).align(photo->gray);
  const ImageAlignment both = ImageAligner(model).align(photo->gray);
  REQUIRE(own.found);
  REQUIRE(both.found);
  REQUIRE(both.mirrored_fit_averaged);
  REQUIRE(both.mirrored_fit_shape.rows() == 68);
  CHECK((both.fit.shape - 0.5 * (own.fit.shape + both.mirrored_fit_shape)).cwiseAbs().maxCoeff() < 1e-9);
  CHECK(both.fitted_shape == own.fitted_shape);
  CHECK(both.fit.confidence == own.fit.confidence);
  // Mirrored back and relabelled: the same face, each point where the photo's fit has it.
  CHECK(both.mirrored_fit_shape(36, 0) < both.mirrored_fit_shape(45, 0));
  CHECK(inter_ocular_nme(both.mirrored_fit_shape, photo->truth) < 0.06);
  CHECK(inter_ocular_nme(both.mirrored_fit_shape, own.fit.shape) < 0.05);
  CHECK(inter_ocular_nme(both.fit.shape, photo->truth) < 0.06);
  // Fits further apart than max_disagreement are not averaged: the photo's own is kept.
  options.enabled = true;
  options.max_disagreement = 1e-6;
  const ImageAlignment apart = ImageAligner(model, {}, {}, {}, {}, options).align(photo->gray);
  CHECK_FALSE(apart.mirrored_fit_averaged);
  CHECK(apart.fit.shape == own.fit.shape);
  options.max_disagreement = 0.0;
  CHECK_THROWS_AS(options.validate(), Error);
  CHECK_THROWS_AS(ImageAligner(model, {}, {}, {}, {}, options), Error);
}

TEST_CASE("image aligner: every fit from a box ends with the fine texture step, when the model has it", "[shared]") {
  const auto photo = frontal_photo();
  if (!photo) return;
  const FaceModel& model = shipped_model();
  REQUIRE_FALSE(model.fine_texture_regressor.empty());
  MirroredFitOptions once;
  once.enabled = false;
  FineTextureStepOptions off;
  off.enabled = false;
  const ImageAlignment with_step = ImageAligner(model, {}, {}, {}, {}, once).align(photo->gray);
  const ImageAlignment without = ImageAligner(model, {}, {}, {}, {}, once, off).align(photo->gray);
  REQUIRE(with_step.found);
  REQUIRE(without.found);
  // The step moves the fit by a fraction of a pixel to a pixel or two, from the same box.
  CHECK(with_step.detection.box == without.detection.box);
  const double moved = (with_step.fit.shape - without.fit.shape).rowwise().norm().mean();
  CHECK(moved > 0.01);
  CHECK(moved < 0.05 * ibug68::inter_ocular_distance(without.fit.shape));
  CHECK(inter_ocular_nme(with_step.fit.shape, photo->truth) < 0.06);
  // The step starts from the fit's parameters and returns its own confidence.
  CHECK(with_step.fit.confidence > 0.0);
  // A model without the regressor: no step, whatever the options say.
  FaceModel without_regressor = model;
  without_regressor.fine_texture_regressor = {};
  const ImageAlignment plain = ImageAligner(without_regressor, {}, {}, {}, {}, once).align(photo->gray);
  CHECK(plain.fit.shape == without.fit.shape);
  off = {};
  off.window = 2;
  CHECK_THROWS_WITH(ImageAligner(model, {}, {}, {}, {}, once, off), Catch::Contains("window must be odd"));
}

TEST_CASE("image aligner and tracker: a fit from a box ends with the response maps' regressor, when the model has it",
          "[shared]") {
  const auto photo = frontal_photo();
  if (!photo) return;
  const FaceModel& model = shipped_model();
  REQUIRE_FALSE(model.response_map_regressor.empty());
  MirroredFitOptions once;
  once.enabled = false;
  ResponseMapStepOptions off;
  off.enabled = false;
  const ImageAlignment corrected = ImageAligner(model, {}, {}, {}, {}, once).align(photo->gray);
  const ImageAlignment uncorrected = ImageAligner(model, {}, {}, {}, {}, once, {}, off).align(photo->gray);
  REQUIRE(corrected.found);
  REQUIRE(uncorrected.found);
  CHECK(corrected.detection.box == uncorrected.detection.box);
  // The correction is the regressor's offsets at the uncorrected fit, nothing else.
  const Shape2D expected = model.response_map_regressor.correct(photo->gray, uncorrected.fit.shape,
                                                                model.still_image_patches(), model.shape);
  CHECK((corrected.fit.shape - expected).cwiseAbs().maxCoeff() < 1e-9);
  CHECK(corrected.fitted_shape == corrected.fit.shape);
  const double moved = (corrected.fit.shape - uncorrected.fit.shape).rowwise().norm().mean();
  CHECK(moved > 0.01);
  CHECK(moved < 0.05 * ibug68::inter_ocular_distance(uncorrected.fit.shape));
  CHECK(inter_ocular_nme(corrected.fit.shape, photo->truth) < 0.06);
  // A model without the regressor is not corrected, whatever the options say.
  FaceModel without_regressor = model;
  without_regressor.response_map_regressor = {};
  CHECK(ImageAligner(without_regressor, {}, {}, {}, {}, once).align(photo->gray).fit.shape == uncorrected.fit.shape);

  // The tracker's fit after a detection takes the same correction, and tracks on from it.
  TrackerOptions options, uncorrected_options;
  uncorrected_options.detection_response_map_step = off;
  Tracker tracker(model, options), plain_tracker(model, uncorrected_options);
  const TrackedFrame first = tracker.track(photo->gray), plain_first = plain_tracker.track(photo->gray);
  REQUIRE(first.status == TrackStatus::Redetected);
  REQUIRE(plain_first.status == TrackStatus::Redetected);
  const double tracker_moved = (first.shape - plain_first.shape).rowwise().norm().mean();
  CHECK(tracker_moved > 0.01);
  CHECK(tracker_moved < 0.05 * ibug68::inter_ocular_distance(plain_first.shape));
  // Its parameters are the corrected landmarks' (the next frame starts there).
  CHECK(mean_point_error(model.shape.instance(first.params.params, first.params.pose), first.shape) <
        0.02 * ibug68::inter_ocular_distance(first.shape));
}

TEST_CASE("image aligner: the profile refit's yaw is checked") {
  ProfileRefitOptions options;
  options.min_yaw_degrees = 95.0;
  CHECK_THROWS_AS(options.validate(), Error);
  options.min_yaw_degrees = 0.0;
  CHECK_THROWS_AS(options.validate(), Error);
  options.min_yaw_degrees = 25.0;
  CHECK_NOTHROW(options.validate());
}

TEST_CASE("image aligner and tracker: a detection's fit takes the still-image experts", "[shared]") {
  const auto photo = frontal_photo();
  if (!photo) return;
  const FaceModel& model = shipped_model();
  REQUIRE_FALSE(model.still_patches.empty());
  CHECK(model.still_patches.num_channels() > model.patches.num_channels());
  FaceModel without = model;  // the same model, its still images fitted with the tracker's experts
  without.still_patches = PatchExperts();
  REQUIRE(&without.still_image_patches() == &without.patches);

  ImageAligner aligner(model), plain_aligner(without);
  const ImageAlignment with_still = aligner.align(photo->gray);
  const ImageAlignment with_plain = plain_aligner.align(photo->gray);
  REQUIRE(with_still.found);
  REQUIRE(with_plain.found);
  CHECK(with_still.fit.shape != with_plain.fit.shape);
  CHECK(inter_ocular_nme(with_still.fit.shape, photo->truth) < 0.06);
  CHECK(inter_ocular_nme(with_plain.fit.shape, photo->truth) < 0.06);

  // The tracker's first frame is a detection's fit: it too differs with the still-image experts.
  Tracker tracker(model), plain_tracker(without);
  const TrackedFrame first = tracker.track(photo->gray);
  const TrackedFrame plain_first = plain_tracker.track(photo->gray);
  REQUIRE(first.status == TrackStatus::Redetected);
  REQUIRE(plain_first.status == TrackStatus::Redetected);
  CHECK(first.shape != plain_first.shape);
}
