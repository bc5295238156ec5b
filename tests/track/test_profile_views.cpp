#include <catch2/catch.hpp>
#include <cmath>

#include "facetrack/core/error.hpp"
#include "facetrack/track/head_pose.hpp"
#include "facetrack/track/profile_views.hpp"
#include "test_data.hpp"

using namespace facetrack;

namespace {
constexpr double kRadians = 3.14159265358979323846 / 180.0;
}

TEST_CASE("profile views: the view follows the yaw with hysteresis") {
  CHECK(choose_view(0.0, FaceView::Frontal, 25, 17.5) == FaceView::Frontal);
  CHECK(choose_view(30 * kRadians, FaceView::Frontal, 25, 17.5) == FaceView::PositiveYaw);
  CHECK(choose_view(-30 * kRadians, FaceView::Frontal, 25, 17.5) == FaceView::NegativeYaw);
  // Between the thresholds the current view stays.
  CHECK(choose_view(20 * kRadians, FaceView::Frontal, 25, 17.5) == FaceView::Frontal);
  CHECK(choose_view(20 * kRadians, FaceView::PositiveYaw, 25, 17.5) == FaceView::PositiveYaw);
  CHECK(choose_view(-20 * kRadians, FaceView::NegativeYaw, 25, 17.5) == FaceView::NegativeYaw);
  // Below the leaving threshold, or turned the other way, it changes.
  CHECK(choose_view(10 * kRadians, FaceView::PositiveYaw, 25, 17.5) == FaceView::Frontal);
  CHECK(choose_view(-30 * kRadians, FaceView::PositiveYaw, 25, 17.5) == FaceView::NegativeYaw);
  CHECK(std::string(to_string(FaceView::PositiveYaw)) == "profile+");
}

TEST_CASE("profile views: the training faces are the turned ones, all turned to positive yaw", "[shared]") {
  FACETRACK_REQUIRE_SHARED(ict, "avatars/ict-face/ibug68_mean_neutral.txt");
  const HeadPoseEstimator estimator = HeadPoseEstimator::load_landmarks_3d(ict);
  auto face_turned = [&](double yaw_degrees, const std::string& name) {
    WeakPerspectivePose pose;
    pose.rotation = Eigen::Vector3d(0.05, yaw_degrees * kRadians, 0.02);
    pose.scale = 8.0;
    pose.translation = Eigen::Vector2d(160, 120);
    LabelledImage item;
    item.name = name;
    item.shape = estimator.project(pose);
    item.image = cv::Mat(240, 320, CV_8U, cv::Scalar(100));
    return item;
  };
  const std::vector<LabelledImage> faces = {face_turned(40, "right"), face_turned(-40, "left"),
                                            face_turned(5, "frontal")};
  const auto positive = positive_yaw_faces(faces, estimator, 25.0);
  REQUIRE(positive.size() == 2);
  CHECK(positive[0].name == "right");
  CHECK(positive[1].name == "left (mirrored)");
  for (const auto& item : positive) CHECK(estimator.estimate(item.shape).rotation.y() > 25 * kRadians);

  LabelledImage unloaded = faces[0];
  unloaded.image = cv::Mat();
  CHECK_THROWS_AS(positive_yaw_faces({unloaded}, estimator, 25.0), Error);
  CHECK_THROWS_AS(positive_yaw_faces(faces, HeadPoseEstimator(), 25.0), Error);
  ProfileViewOptions options;
  options.min_yaw_degrees = 95;
  CHECK_THROWS_AS(options.validate(), Error);
}
