#include <catch2/catch.hpp>

#include "facetrack/core/error.hpp"
#include "facetrack/retarget/avatar.hpp"
#include "facetrack/retarget/key_shapes.hpp"
#include "retarget_fixtures.hpp"
#include "test_data.hpp"

using namespace facetrack;
using namespace facetrack::testing;

namespace {

std::vector<Points3D> deformed(const Points3D& base, const std::vector<Points3D>& deltas) {
  std::vector<Points3D> out;
  for (const auto& d : deltas) out.push_back(base + d);
  return out;
}

}  // namespace

TEST_CASE("key shapes: the landmark triangulation leaves out the mouth interior") {
  FACETRACK_REQUIRE_SHARED(root, "avatars/ict-face/ict-face.glb");
  const Avatar avatar = load_avatar(root);
  const auto triangles = landmark_triangulation(avatar.landmark_neutral());
  CHECK(triangles.size() > 90);
  std::vector<int> used(68, 0);
  for (const auto& t : triangles) {
    CHECK_FALSE((t[0] >= 60 && t[1] >= 60 && t[2] >= 60));
    for (int i : t) used[static_cast<std::size_t>(i)] = 1;
  }
  CHECK(std::count(used.begin(), used.end(), 1) == 68);  // every landmark is in some triangle
}

TEST_CASE("deformation transfer onto the source itself reproduces the deformations") {
  const Points3D base = face_points();
  const auto deltas = random_deltas(base, 4, 3);
  const auto triangles = landmark_triangulation(base);
  const auto result = deformation_transfer(base, deformed(base, deltas), base, triangles);
  REQUIRE(result.size() == 4);
  for (std::size_t k = 0; k < 4; ++k) CHECK((result[k] - base - deltas[k]).cwiseAbs().maxCoeff() < 1e-9);
}

TEST_CASE("deformation transfer onto a scaled copy gives the scaled deformations") {
  const Points3D base = face_points();
  const auto deltas = random_deltas(base, 3, 5);
  const Points3D target = 1.7 * base;
  const auto result = deformation_transfer(base, deformed(base, deltas), target, landmark_triangulation(base));
  for (std::size_t k = 0; k < 3; ++k) CHECK((result[k] - target - 1.7 * deltas[k]).cwiseAbs().maxCoeff() < 1e-8);
}

TEST_CASE("deformation transfer of the ICT avatar onto itself reproduces its blendshapes at the landmarks",
          "[shared]") {
  FACETRACK_REQUIRE_SHARED(root, "avatars/ict-face/ict-face.glb");
  const Avatar avatar = load_avatar(root);
  const KeyShapes keys = make_key_shapes(avatar, avatar.landmark_neutral());
  REQUIRE(keys.num_shapes() == avatar.num_blendshapes());
  CHECK(keys.names == avatar.names());
  for (int j = 0; j < keys.num_shapes(); ++j)
    CHECK((keys.deltas[static_cast<std::size_t>(j)] - avatar.landmark_delta(j)).cwiseAbs().maxCoeff() < 1e-8);
  const Eigen::VectorXd b = Eigen::VectorXd::Constant(avatar.num_blendshapes(), 0.1);
  CHECK((keys.evaluate(b) - avatar.landmarks(b)).cwiseAbs().maxCoeff() < 1e-8);
}

TEST_CASE("deformation transfer refuses mismatched input") {
  const Points3D base = face_points();
  const auto triangles = landmark_triangulation(base);
  CHECK_THROWS_AS(deformation_transfer(base, {base}, base.topRows(60), triangles), Error);
  CHECK_THROWS_AS(deformation_transfer(base, {base.topRows(10)}, base, triangles), Error);
  CHECK_THROWS_AS(deformation_transfer(base, {base}, base, {{0, 1, 99}}), Error);
  DeformationTransferOptions bad;
  bad.anchor_weight = 0;
  CHECK_THROWS_AS(deformation_transfer(base, {base}, base, triangles, bad), Error);
}
