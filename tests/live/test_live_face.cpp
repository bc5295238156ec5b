// LiveFaceState: tracked frames pass through, lost ones ease to neutral, nothing stale or NaN.

#include <catch2/catch.hpp>
#include <cmath>

#include "facetrack/core/geometry3d.hpp"
#include "facetrack/live/live_face.hpp"

using namespace facetrack;

namespace {

FrameResult frame(double t, bool success, std::vector<double> coefficients, Eigen::Vector3d rotation = {0, 0, 0}) {
  FrameResult f;
  f.timestamp = t;
  f.success = success;
  f.coefficients = std::move(coefficients);
  f.rotation = rotation;
  return f;
}

}  // namespace

TEST_CASE("the head rotation in face axes is the camera rotation conjugated by F") {
  // A turn to the subject's right (positive yaw in camera axes) is a negative turn about the
  // face's +y: the nose (+z) moves towards the face's right (-x).
  const Eigen::Quaterniond q = head_rotation_in_face_axes({0, 0.3, 0});
  const Eigen::Vector3d nose = q * Eigen::Vector3d(0, 0, 1);
  CHECK(nose.x() == Approx(-std::sin(0.3)));
  CHECK(nose.z() == Approx(std::cos(0.3)));
  // Looking down (positive pitch) brings the nose down (-y in face axes).
  CHECK((head_rotation_in_face_axes({0.2, 0, 0}) * Eigen::Vector3d(0, 0, 1)).y() == Approx(-std::sin(0.2)));
  CHECK(head_rotation_in_face_axes({0.1, -0.4, 0.25}).norm() == Approx(1.0));
}

TEST_CASE("a tracked frame passes through; a lost face eases to neutral from the last tracked one") {
  LiveFaceState state(2, LiveFaceOptions{0.5});
  const LiveFace& first = state.update(frame(0.0, true, {0.8, 0.4}, {0, 0.3, 0}));
  CHECK(first.tracked);
  CHECK(first.values == std::vector<double>{0.8, 0.4});
  const Eigen::Quaterniond turned = first.head;

  // Lost at 0.25 s (half way): smoothstep(0.5) = 0.5, the values halved, the head half way.
  const LiveFace& half = state.update(frame(0.25, false, {}));
  CHECK_FALSE(half.tracked);
  CHECK(half.values[0] == Approx(0.4));
  CHECK(half.values[1] == Approx(0.2));
  CHECK(half.head.angularDistance(Eigen::Quaterniond::Identity()) ==
        Approx(0.5 * turned.angularDistance(Eigen::Quaterniond::Identity())));
  // After ease_seconds: neutral, and it stays there.
  for (double t : {0.5, 0.9, 3.0}) {
    const LiveFace& later = state.update(frame(t, false, {}));
    CHECK(later.values == std::vector<double>{0.0, 0.0});
    CHECK(later.head.angularDistance(Eigen::Quaterniond::Identity()) < 1e-9);
  }
  // The face comes back: its own values at once.
  CHECK(state.update(frame(3.1, true, {0.1, 0.2})).values == std::vector<double>{0.1, 0.2});
}

TEST_CASE("a failed solve (NaN coefficients) counts as no face; a sequence that starts without one is neutral") {
  LiveFaceState state(2, LiveFaceOptions{0.0});
  const LiveFace& none = state.update(frame(0.0, false, {}));
  CHECK_FALSE(none.tracked);
  CHECK(none.values == std::vector<double>{0.0, 0.0});
  state.update(frame(0.1, true, {0.5, 0.5}));
  const LiveFace& failed = state.update(frame(0.2, true, {std::nan(""), 0.5}));
  CHECK_FALSE(failed.tracked);
  for (double v : failed.values) CHECK(std::isfinite(v));
  CHECK(failed.values == std::vector<double>{0.0, 0.0});  // ease_seconds 0: neutral at once
  // Wrong coefficient count: not a face either.
  CHECK_FALSE(state.update(frame(0.3, true, {0.5})).tracked);
}

TEST_CASE("LiveFaceOptions are validated") {
  CHECK_NOTHROW(LiveFaceOptions{}.validate());
  CHECK_THROWS(LiveFaceOptions{-1}.validate());
  CHECK_THROWS(LiveFaceOptions{std::nan("")}.validate());
}
