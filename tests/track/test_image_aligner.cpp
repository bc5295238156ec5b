// Landmarks in a still image (ImageAligner): detect, place, refine the start, fit; which
// detections are accepted; and the profile refit's options.

#include <catch2/catch.hpp>
#include <cmath>

#include "facetrack/core/error.hpp"
#include "facetrack/core/evaluation.hpp"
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
  // The profile refit takes over only for a head turned beyond its yaw (this photo's is near it).
  const double yaw = std::abs(head_pose_estimator(shipped_model()).estimate(alignment.fit.shape).rotation.y());
  INFO("yaw " << yaw * 57.29577951308232 << " degrees");
  CHECK((alignment.view == FaceView::Frontal) == (yaw * 57.29577951308232 < ProfileRefitOptions{}.min_yaw_degrees));
  CHECK(alignment.fit.status != FitStatus::BadStart);
  CHECK(alignment.fit.status != FitStatus::Diverged);
  CHECK(alignment.fit.confidence > 0.0);
  CHECK(inter_ocular_nme(alignment.fit.shape, photo->truth) < 0.06);
  const Eigen::RowVector2d centre = photo->truth.colwise().mean();
  CHECK(alignment.detection.box.contains(cv::Point2d(centre.x(), centre.y())));
  // The same fit from the same box: align_in_box is what align does with the detector's box.
  const ImageAlignment in_box = aligner.align_in_box(photo->gray, alignment.detection);
  CHECK(in_box.fit.shape == alignment.fit.shape);
  // The plain CLM fits too, a little less well than the default clm+aam (docs/results.md).
  FitOptions clm;
  clm.method = FitMethod::Clm;
  const ImageAlignment plain = ImageAligner(shipped_model(), clm).align(photo->gray);
  REQUIRE(plain.found);
  CHECK(inter_ocular_nme(plain.fit.shape, photo->truth) < 0.08);
}

TEST_CASE("image aligner: no detection is no face; a rotated box must give a confident fit", "[shared]") {
  const auto photo = frontal_photo();
  if (!photo) return;
  const ImageAligner aligner(shipped_model());
  CHECK_FALSE(aligner.align_detections(photo->gray, {}).found);
  // A box on a blank image: the fit finds nothing to hold on to. From an upright box it is
  // still "found" (the caller asked for that box); from a box of the rotated search, whose
  // boxes are less sure, it is refused.
  const cv::Mat blank(photo->gray.size(), CV_8U, cv::Scalar(128));
  FaceDetection box;
  box.box = cv::Rect2d(100, 100, 120, 120);
  CHECK(aligner.align_detections(blank, {box}).found);
  box.rotation = 0.4;
  CHECK_FALSE(aligner.align_detections(blank, {box}).found);
  // The first accepted detection wins: the refused rotated box, then the real face's box.
  ImageAligner detecting(shipped_model());
  const std::vector<FaceDetection> detections = detecting.detector().detect(photo->gray);
  REQUIRE_FALSE(detections.empty());
  const ImageAlignment second = aligner.align_detections(blank, {box, detections.front()});
  CHECK(second.found);
  CHECK(second.detection.rotation == 0.0);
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
