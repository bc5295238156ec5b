// The per-video tracker: detect, follow from frame to frame, lose the face and find it again,
// on a real photo moved a little every frame (a video whose truth is known).

#include <catch2/catch.hpp>
#include <cmath>

#include "facetrack/core/error.hpp"
#include "facetrack/core/evaluation.hpp"
#include "facetrack/track/tracker.hpp"
#include "track_photo.hpp"

using namespace facetrack;
using namespace facetrack::testing;

TEST_CASE("tracker: detects the face, follows it as it moves, loses it on a blank frame and finds it again",
          "[shared]") {
  const auto photo = frontal_photo();
  if (!photo) return;
  const FaceModel& model = shipped_model();
  Tracker tracker(model);
  const TrackerOptions& options = tracker.options();

  const TrackedFrame first = tracker.track(photo->gray);
  INFO(first.reason);
  REQUIRE(first.status == TrackStatus::Redetected);
  CHECK(first.success());
  CHECK(first.view == FaceView::Frontal);
  CHECK(first.confidence >= options.min_confidence);
  CHECK(inter_ocular_nme(first.shape, photo->truth) < 0.08);
  // Two pixels right and one down per frame: each fit starts from the last one, moved as the
  // last frame moved, and lands on the moved face.
  for (int k = 1; k <= 5; ++k) {
    const LabelledPhoto frame = shifted(*photo, 2.0 * k, 1.0 * k);
    const TrackedFrame tracked = tracker.track(frame.gray);
    INFO("frame " << k << ": " << tracked.reason);
    CHECK(tracked.status == TrackStatus::Tracked);
    CHECK(inter_ocular_nme(tracked.shape, frame.truth) < 0.08);
    // It follows the motion: the fitted face moved with the photo, not by chance near it.
    const Eigen::RowVector2d moved = tracked.shape.colwise().mean() - first.shape.colwise().mean();
    CHECK(moved.x() == Approx(2.0 * k).margin(1.5));
    CHECK(moved.y() == Approx(1.0 * k).margin(1.5));
  }
  const cv::Mat blank(photo->gray.size(), CV_8U, cv::Scalar(128));
  const TrackedFrame lost = tracker.track(blank);
  INFO(lost.reason);
  CHECK(lost.status == TrackStatus::Lost);
  CHECK_FALSE(lost.success());
  CHECK(lost.shape.rows() == 0);
  CHECK_THAT(lost.reason, Catch::Contains("lost") || Catch::Contains("no face"));
  const TrackedFrame again = tracker.track(photo->gray);
  CHECK(again.status == TrackStatus::Redetected);
  CHECK(inter_ocular_nme(again.shape, photo->truth) < 0.08);

  const TrackerStatistics& stats = tracker.statistics();
  CHECK(stats.frames == 8);
  CHECK(stats.tracked == 7);
  CHECK(stats.redetections == 1);        // the first detection is not a re-detection
  CHECK(stats.local_redetections == 1);  // found where it was lost, without a whole-image search
  // The first frame, the blank one (once the tracking fit lost the face) and the face's return.
  CHECK(stats.detector_runs == 3);
  CHECK(stats.cuts == 0);  // neither the small moves nor the blank frame (no contrast) are cuts
  // reset() forgets the face: the next frame is a detection again.
  tracker.reset();
  CHECK(tracker.track(photo->gray).status == TrackStatus::Redetected);
}

TEST_CASE("tracker: the CSV row of a frame, tracked and lost", "[shared]") {
  const auto photo = frontal_photo();
  if (!photo) return;
  Tracker tracker(shipped_model());
  const TrackedFrame tracked = tracker.track(photo->gray);
  REQUIRE(tracked.success());
  const FrameResult row = to_frame_result(tracked, 12, 0.5);
  CHECK(row.frame == 12);
  CHECK(row.timestamp == 0.5);
  CHECK(row.success);
  CHECK(row.confidence == tracked.confidence);
  CHECK(row.shape == tracked.shape);
  const FrameResult lost = to_frame_result(TrackedFrame{}, 13, 0.54);
  CHECK_FALSE(lost.success);
  CHECK(lost.shape.rows() == 0);
}

TEST_CASE("tracker: bad options and frames are errors, not a crash", "[shared]") {
  const auto photo = frontal_photo();
  if (!photo) return;
  const FaceModel& model = shipped_model();
  TrackerOptions options;
  options.min_confidence = 1.5;
  CHECK_THROWS_AS(Tracker(model, options), Error);
  options = {};
  options.redetect_interval = 0;
  CHECK_THROWS_AS(Tracker(model, options), Error);
  options = {};
  options.profile_leave_degrees = 30.0;  // beyond the entering yaw
  CHECK_THROWS_AS(Tracker(model, options), Error);
  for (const double weight : {-0.1, 1.5, std::nan("")}) {
    options = {};
    options.own_texture_weight = weight;
    CHECK_THROWS_AS(Tracker(model, options), Error);
    options = {};
    options.own_texture_update = weight;
    CHECK_THROWS_AS(Tracker(model, options), Error);
  }
  options = {};
  options.own_texture_update_interval = 0;
  CHECK_THROWS_AS(Tracker(model, options), Error);
  for (const double correlation : {-0.1, 1.0, std::nan("")}) {
    options = {};
    options.cut_correlation = correlation;
    CHECK_THROWS_AS(Tracker(model, options), Error);
  }
  Tracker tracker(model);
  CHECK_THROWS_AS(tracker.track(cv::Mat()), Error);
  CHECK_THROWS_AS(tracker.track(cv::Mat(10, 10, CV_8UC3)), Error);
}

// The profile refit after a detection (TrackerOptions::detection_profile_refit, refit_turned_head):
// two photos of heads turned about 30 degrees. The frontal fit after the detection is the same with
// and without the refit; the refit takes over only where it is at least as confident.
TEST_CASE("tracker: a turned head's detection is fitted again with its profile view when that is surer",
          "[shared]") {
  const FaceModel& model = shipped_model();
  if (model.profiles.empty() || model.head_pose.empty()) return;
  TrackerOptions without;
  without.detection_profile_refit = false;
  SECTION("the profile view's fit is surer: it is kept, and the face tracked in that view") {
    const auto photo = shared_photo("afw_2863107962_3");  // turned to negative yaw
    if (!photo) return;
    Tracker frontal_only(model, without), refitting(model);
    const TrackedFrame frontal = frontal_only.track(photo->gray);
    const TrackedFrame refitted = refitting.track(photo->gray);
    REQUIRE(frontal.status == TrackStatus::Redetected);
    REQUIRE(refitted.status == TrackStatus::Redetected);
    CHECK(frontal.view == FaceView::Frontal);
    CHECK(refitted.view == FaceView::NegativeYaw);
    CHECK(refitted.confidence >= frontal.confidence);
    CHECK(inter_ocular_nme(refitted.shape, photo->truth) < 0.08);
    const TrackedFrame next = refitting.track(photo->gray);
    CHECK(next.status == TrackStatus::Tracked);
    CHECK(next.view == FaceView::NegativeYaw);
  }
  SECTION("the frontal fit is surer: it stays, whatever the yaw") {
    // Turned further, to negative yaw; the shipped model's frontal fit of it is the surer.
    const auto photo = shared_photo("afw_4573422380_2");
    if (!photo) return;
    Tracker frontal_only(model, without), refitting(model);
    const TrackedFrame frontal = frontal_only.track(photo->gray);
    const TrackedFrame refitted = refitting.track(photo->gray);
    REQUIRE(refitted.head_pose);
    CHECK(refitted.head_pose->rotation.y() * 180.0 / M_PI < -without.profile_enter_degrees);
    CHECK(refitted.view == FaceView::Frontal);
    CHECK(refitted.shape.isApprox(frontal.shape));
  }
}

// A hard cut (TrackerOptions::cut_correlation): the photo on the left of a grey frame twice its
// width, then, from one frame to the next, on its right. The tracker takes the new shot as one
// and looks for the face in the whole image at once, not near where the last one was.
TEST_CASE("tracker: a hard cut starts a new shot, found by a whole-image search", "[shared]") {
  const auto photo = frontal_photo();
  if (!photo) return;
  const auto on_side = [&](bool right) {
    LabelledPhoto frame{cv::Mat(photo->gray.rows, 2 * photo->gray.cols, CV_8U, cv::Scalar(128)), photo->truth};
    const int x = right ? photo->gray.cols : 0;
    photo->gray.copyTo(frame.gray(cv::Rect(x, 0, photo->gray.cols, photo->gray.rows)));
    frame.truth.col(0).array() += x;
    return frame;
  };
  const LabelledPhoto left = on_side(false), right = on_side(true);
  for (const double cut_correlation : {0.5, 0.0}) {
    TrackerOptions options;
    options.cut_correlation = cut_correlation;
    Tracker tracker(shipped_model(), options);
    REQUIRE(tracker.track(left.gray).success());
    REQUIRE(tracker.track(left.gray).status == TrackStatus::Tracked);
    const TrackedFrame after_cut = tracker.track(right.gray);
    INFO("cut_correlation " << cut_correlation << ": " << after_cut.reason);
    const TrackerStatistics& stats = tracker.statistics();
    if (cut_correlation > 0.0) {
      CHECK(stats.cuts == 1);
      CHECK(after_cut.status == TrackStatus::Redetected);
      CHECK(inter_ocular_nme(after_cut.shape, right.truth) < 0.08);
      CHECK(stats.redetections == 1);
      CHECK(stats.local_redetections == 0);  // not searched for near the last face
    } else {
      CHECK(stats.cuts == 0);
      CHECK(after_cut.success());
    }
  }
}

TEST_CASE("tracker: while lost it runs the detector every redetect_interval frames", "[shared]") {
  const auto photo = frontal_photo();
  if (!photo) return;
  TrackerOptions options;
  options.redetect_interval = 3;
  Tracker tracker(shipped_model(), options);
  const cv::Mat blank(photo->gray.size(), CV_8U, cv::Scalar(128));
  for (int k = 0; k < 6; ++k) CHECK(tracker.track(blank).status == TrackStatus::Lost);
  CHECK(tracker.statistics().detector_runs == 2);
}

TEST_CASE("tracker: a face that stays lost is searched for completely at first, then every few searches", "[shared]") {
  const auto photo = frontal_photo();
  if (!photo) return;
  TrackerOptions options;
  options.complete_searches_after_loss = 3;
  options.complete_search_interval = 4;
  Tracker tracker(shipped_model(), options);
  const cv::Mat blank(photo->gray.size(), CV_8U, cv::Scalar(128));
  // Searches 1-3 complete, then 4, 8 and 12 of searches 4-13 (counted from 0 after the first 3).
  for (int k = 0; k < 13; ++k) CHECK_FALSE(tracker.track(blank).success());
  CHECK(tracker.statistics().detector_runs == 13);
  CHECK(tracker.statistics().complete_searches == 6);
  // The frontal face that comes back is found at once, by the frontal cascade's search alone,
  // and a loss after it starts the count again.
  CHECK(tracker.track(photo->gray).success());
  for (int k = 0; k < 3; ++k) CHECK_FALSE(tracker.track(blank).success());
  CHECK(tracker.statistics().complete_searches == 9);
  options.complete_search_interval = 0;
  CHECK_THROWS_WITH(options.validate(), Catch::Contains("complete_search_interval"));
}

// The frame-to-frame fits' template is the face's own texture (TrackerOptions::own_texture_weight),
// sampled at the detection fit: the texture residual the tracking fit leaves is then far smaller
// than against the model's mean, and stays so as the template is updated.
TEST_CASE("tracker: the tracking fits measure the texture against the face's own", "[shared]") {
  const auto photo = frontal_photo();
  if (!photo) return;
  const FaceModel& model = shipped_model();
  double cost[2] = {0.0, 0.0};
  for (const int own : {0, 1}) {
    TrackerOptions options;
    options.own_texture_weight = own;
    options.own_texture_update_interval = 3;
    Tracker tracker(model, options);
    REQUIRE(tracker.track(photo->gray).status == TrackStatus::Redetected);
    for (int k = 1; k <= 12; ++k) {
      const LabelledPhoto frame = shifted(*photo, 0.5 * k, 0.25 * k);
      const TrackedFrame tracked = tracker.track(frame.gray);
      REQUIRE(tracked.status == TrackStatus::Tracked);
      CHECK(inter_ocular_nme(tracked.shape, frame.truth) < 0.08);
      cost[own] += tracked.texture_cost;
    }
  }
  INFO("texture cost over 12 tracked frames: " << cost[0] << " against the model's mean, " << cost[1]
                                               << " against the face's own texture");
  CHECK(cost[1] < 0.2 * cost[0]);
}
