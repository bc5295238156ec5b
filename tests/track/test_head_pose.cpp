#include <catch2/catch.hpp>
#include <cstring>

#include "facetrack/core/error.hpp"
#include "facetrack/core/model_file.hpp"
#include "facetrack/track/face_model.hpp"
#include "facetrack/track/head_pose.hpp"
#include "model_fixtures.hpp"
#include "test_data.hpp"
#include "track_fixtures.hpp"

using namespace facetrack;
using facetrack::testing::TempDir;

namespace {

Points3D test_head() {
  return facetrack::testing::mean_head_from(facetrack::testing::synthetic_face(0, 0));
}

WeakPerspectivePose turned_pose() {
  WeakPerspectivePose pose;
  pose.rotation = {0.15, -0.6, 0.05};
  pose.scale = 1.7;
  pose.translation = {160, 120};
  return pose;
}

// A HEAD section with this payload.
ModelFile head_file(const ByteWriter& payload, std::uint32_t version = HeadPoseEstimator::kSectionVersion) {
  ModelFile file;
  file.add(HeadPoseEstimator::kSectionTag, version, payload);
  return file;
}

}  // namespace

TEST_CASE("head pose: the pose of a projected mean head is recovered, whatever its jaw does") {
  const HeadPoseEstimator estimator(test_head());
  const WeakPerspectivePose truth = turned_pose();
  Shape2D image = estimator.project(truth);
  const WeakPerspectivePose pose = estimator.estimate(image);
  CHECK(rotation_distance(pose.rotation, truth.rotation) < 1e-9);
  CHECK(pose.scale == Approx(truth.scale).epsilon(1e-10));
  CHECK((pose.translation - truth.translation).norm() < 1e-8);
  // The jaw slides along the silhouette in images: it is not used.
  image.topRows(17).array() += 9.0;
  CHECK(rotation_distance(estimator.estimate(image).rotation, truth.rotation) < 1e-9);
}

TEST_CASE("head pose: a mean head must be 68 finite points, not all in a plane") {
  CHECK(HeadPoseEstimator().empty());
  CHECK_THROWS_WITH(HeadPoseEstimator(Points3D::Zero(67, 3)), Catch::Contains("67 points (68 expected)"));
  Points3D head = test_head();
  head(40, 1) = std::nan("");
  CHECK_THROWS_WITH(HeadPoseEstimator(head), Catch::Contains("non-finite"));
  Points3D flat = test_head();
  flat.col(2).setConstant(1.0);
  CHECK_THROWS_WITH(HeadPoseEstimator(flat), Catch::Contains("all in a plane"));
  TempDir dir;
  facetrack::testing::write_landmarks_3d(dir / "flat.txt", flat);
  CHECK_THROWS_WITH(HeadPoseEstimator::load_landmarks_3d(dir / "flat.txt"),
                    Catch::Contains("flat.txt: not a mean 3D head (the points are all in a plane)"));
  facetrack::testing::write_landmarks_3d(dir / "head.txt", test_head());
  CHECK(HeadPoseEstimator::load_landmarks_3d(dir / "head.txt").mean_head().isApprox(test_head(), 1e-15));
}

TEST_CASE("head pose: section HEAD round-trips, and newer or corrupt ones are refused") {
  const HeadPoseEstimator estimator(test_head());
  TempDir dir;
  ModelFile file;
  estimator.write(file);
  file.save(dir / "head.ftm");
  const ModelFile loaded = ModelFile::load(dir / "head.ftm");
  const HeadPoseEstimator back = HeadPoseEstimator::read(loaded);
  CHECK(back.mean_head() == estimator.mean_head());
  ModelFile again;
  back.write(again);
  CHECK(again.section(HeadPoseEstimator::kSectionTag).payload == loaded.section(HeadPoseEstimator::kSectionTag).payload);
  // Its layout (docs/model-format.md): one matrix_f64, 68 x 3, column-major.
  const auto& payload = loaded.section(HeadPoseEstimator::kSectionTag).payload;
  REQUIRE(payload.size() == 8 + 8 * 68 * 3);
  double first_y = 0;
  std::memcpy(&first_y, payload.data() + 8 + 8 * 68, 8);
  CHECK(first_y == estimator.mean_head()(0, 1));

  CHECK_THROWS_WITH(HeadPoseEstimator::read(ModelFile()), Catch::Contains("no HEAD section"));
  ByteWriter good;
  good.matrix_f64(test_head());
  CHECK_THROWS_WITH(HeadPoseEstimator::read(head_file(good, HeadPoseEstimator::kSectionVersion + 1)),
                    Catch::Contains("section HEAD: version 2 was written by a newer facetrack"));
  ByteWriter two_d;
  two_d.matrix_f64(Eigen::MatrixXd::Ones(68, 2));
  CHECK_THROWS_WITH(HeadPoseEstimator::read(head_file(two_d)), Catch::Contains("corrupt (the mean head's points"));
  ByteWriter short_head;
  short_head.matrix_f64(Eigen::MatrixXd(test_head().topRows(60)));
  CHECK_THROWS_WITH(HeadPoseEstimator::read(head_file(short_head)),
                    Catch::Contains("corrupt (mean 3D head: 60 points (68 expected))"));
  Points3D flat = test_head();
  flat.col(0).setZero();
  ByteWriter flat_head;
  flat_head.matrix_f64(flat);
  CHECK_THROWS_WITH(HeadPoseEstimator::read(head_file(flat_head)), Catch::Contains("all in a plane"));
  ByteWriter longer = good;
  longer.u32(7);
  CHECK_THROWS_WITH(HeadPoseEstimator::read(head_file(longer)), Catch::Contains("unexpected bytes"));
  ByteWriter truncated;
  truncated.u32(68);
  truncated.u32(3);
  truncated.f64(1.0);
  CHECK_THROWS_WITH(HeadPoseEstimator::read(head_file(truncated)), Catch::Contains("truncated"));
}

TEST_CASE("head pose: a 3D landmark file given overrides the model's mean head") {
  FaceModel model;
  CHECK(head_pose_estimator(model).empty());
  model.head_pose = HeadPoseEstimator(test_head());
  CHECK(head_pose_estimator(model).mean_head() == test_head());
  TempDir dir;
  const Points3D other = 2.0 * test_head();
  facetrack::testing::write_landmarks_3d(dir / "other.txt", other);
  CHECK(head_pose_estimator(model, dir / "other.txt").mean_head().isApprox(other, 1e-15));
  CHECK_THROWS_WITH(head_pose_estimator(model, dir / "missing.txt"), Catch::Contains("missing.txt"));
}
