#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>
#include <random>

#include "facetrack/core/error.hpp"
#include "facetrack/core/geometry3d.hpp"
#include "test_data.hpp"

using namespace facetrack;
using facetrack::testing::TempDir;

namespace {

constexpr double kRadians = 3.14159265358979323846 / 180.0;

// 68 points of a head-like, not flat, cloud in avatar axes (+y up, +z towards the camera).
Points3D head_points() {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Points3D p(68, 3);
  for (int i = 0; i < 68; ++i) p.row(i) << 7 * u(rng), 9 * u(rng), 3 * u(rng) + 2;
  return p;
}

void write_text(const std::filesystem::path& path, const std::string& text) {
  std::ofstream(path) << text;
}

std::string ict_file(int points, const std::string& extra = {}) {
  std::string text = "# vertex_id x y z\n";
  for (int i = 0; i < points; ++i)
    text += std::to_string(100 + i) + " " + std::to_string(i) + ".5 " + std::to_string(-i) + " 0.25\n";
  return text + extra;
}

}  // namespace

TEST_CASE("geometry3d: Euler angles and rotation matrices convert both ways") {
  for (const Eigen::Vector3d e :
       {Eigen::Vector3d(0.1, -0.4, 0.3), Eigen::Vector3d(-1.2, 1.1, 2.5), Eigen::Vector3d(0.0, 0.0, 0.0)}) {
    const Eigen::Matrix3d r = euler_to_matrix(e);
    CHECK((r * r.transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-12);
    CHECK((matrix_to_euler(r) - e).norm() < 1e-12);
    CHECK(rotation_distance(e, e) == Approx(0.0).margin(1e-7));
  }
  // R = Rx Ry Rz: a pure yaw is a rotation about the camera's y axis.
  const Eigen::Matrix3d yaw = euler_to_matrix({0, 0.3, 0});
  CHECK(yaw(0, 2) == Approx(std::sin(0.3)));
  CHECK(rotation_distance({0, 0.3, 0}, {0, -0.2, 0}) == Approx(0.5));
}

TEST_CASE("geometry3d: the pose's axes are the avatar's turned into the camera's") {
  WeakPerspectivePose pose;
  pose.scale = 2.0;
  pose.translation = {100, 50};
  Points3D p(2, 3);
  p.row(0) << 1, 0, 0;  // +x: the subject's left, the image's right for a frontal face
  p.row(1) << 0, 1, 0;  // +y: up, so towards smaller image y
  const Shape2D frontal = pose.project(p);
  CHECK(frontal(0, 0) == Approx(102));
  CHECK(frontal(0, 1) == Approx(50));
  CHECK(frontal(1, 0) == Approx(100));
  CHECK(frontal(1, 1) == Approx(48));
  // +z points at the camera: depth (away from the camera) is negative.
  Points3D nose(1, 3);
  nose << 0, 0, 1;
  CHECK(pose.depth(nose)(0) == Approx(-1));
  // Positive yaw turns the nose towards the image's left, positive pitch down.
  pose.rotation = {0, 20 * kRadians, 0};
  CHECK(pose.project(nose)(0, 0) < 100);
  pose.rotation = {20 * kRadians, 0, 0};
  CHECK(pose.project(nose)(0, 1) > 50);
}

TEST_CASE("geometry3d: the closed-form pose recovers a pose from its projection") {
  const Points3D points = head_points();
  WeakPerspectivePose truth;
  truth.rotation = {0.2, -0.5, 0.1};
  truth.scale = 6.5;
  truth.translation = {320, 240};
  const Shape2D image = truth.project(points);
  const WeakPerspectivePose pose = initial_pose(points, image);
  CHECK(rotation_distance(pose.rotation, truth.rotation) < 1e-9);
  CHECK(pose.scale == Approx(truth.scale).epsilon(1e-10));
  CHECK((pose.translation - truth.translation).norm() < 1e-8);
  // Weights: a point weighted 0 may be anywhere.
  Shape2D moved = image;
  moved.row(3) += Eigen::RowVector2d(40, -30);
  Eigen::VectorXd weights = Eigen::VectorXd::Ones(68);
  weights(3) = 0;
  CHECK(rotation_distance(initial_pose(points, moved, weights).rotation, truth.rotation) < 1e-9);
}

TEST_CASE("geometry3d: 3D landmark files are read as they are, and bad ones refused with file:line") {
  TempDir dir;
  write_text(dir / "mean.txt", ict_file(68, "\n# trailing comment\n"));
  const Points3D points = read_landmarks_3d(dir / "mean.txt");
  REQUIRE(points.rows() == 68);
  CHECK(points(2, 0) == 2.5);
  CHECK(points(2, 1) == -2.0);  // no axis flip: the file's own axes
  CHECK(points(2, 2) == 0.25);

  // "x y z" without the vertex id, and comments after the numbers.
  std::string plain;
  for (int i = 0; i < 68; ++i) plain += std::to_string(i) + " 1 2  # point\n";
  write_text(dir / "plain.txt", plain);
  CHECK(read_landmarks_3d(dir / "plain.txt")(5, 0) == 5.0);

  const auto refused = [&](const std::string& text, const std::string& message) {
    write_text(dir / "bad.txt", text);
    CHECK_THROWS_WITH(read_landmarks_3d(dir / "bad.txt"), Catch::Contains("bad.txt") && Catch::Contains(message));
  };
  refused(ict_file(67), "67 points (68 expected)");
  refused(ict_file(68, "999 1 2 3\n"), ":70: more than 68 points");
  refused(ict_file(3, "12 1 2\n7 1 2 3 4\n"), ":6: expected 'vertex_id x y z'");
  refused(ict_file(2, "5 1,5 2 3\n"), ":4: '1,5' is not a number");
  refused(ict_file(2, "5 nan 2 3\n"), "'nan' is not a number");
  CHECK_THROWS_WITH(read_landmarks_3d(dir / "none.txt"), Catch::Contains("none.txt: 3D landmark file not found"));
  CHECK_THROWS_WITH(read_landmarks_3d(dir.path()), Catch::Contains("is a folder"));
}

TEST_CASE("geometry3d: the ICT mean head reads as 68 points in avatar axes", "[shared]") {
  FACETRACK_REQUIRE_SHARED(ict, "avatars/ict-face/ibug68_mean_neutral.txt");
  const Points3D head = read_landmarks_3d(ict);
  REQUIRE(head.rows() == 68);
  // The nose tip (30) is in front of the eye corners (36, 45), the chin (8) below the eyes.
  CHECK(head(30, 2) > head(36, 2));
  CHECK(head(8, 1) < head(36, 1));
  // The subject's left eye corner (45) is at +x.
  CHECK(head(45, 0) > head(36, 0));
}
