#include <catch2/catch.hpp>
#include <cmath>

#include "facetrack/geometry.hpp"

using namespace facetrack;

namespace {
Shape2D random_shape(int n, unsigned seed) {
  std::srand(seed);
  return Shape2D::Random(n, 2) * 50.0;
}
}  // namespace

TEST_CASE("as_vector interleaves x and y") {
  Shape2D s(2, 2);
  s << 1, 2, 3, 4;
  const Eigen::VectorXd v = as_vector(s);
  CHECK(v(0) == 1);
  CHECK(v(1) == 2);
  CHECK(v(2) == 3);
  CHECK(v(3) == 4);
  CHECK(as_shape(v) == s);
}

TEST_CASE("similarity transform algebra") {
  const auto t = SimilarityTransform::from_scale_rotation(2.0, 0.3, 5.0, -7.0);
  CHECK(t.scale() == Approx(2.0));
  CHECK(t.rotation() == Approx(0.3));
  const Eigen::Vector2d p(3.0, 4.0);
  const Eigen::Vector2d back = t.inverse().apply(t.apply(p));
  CHECK((back - p).norm() < 1e-12);
  const auto u = SimilarityTransform::from_scale_rotation(0.5, -1.1, 1.0, 2.0);
  CHECK(((t * u).apply(p) - t.apply(u.apply(p))).norm() < 1e-12);
}

TEST_CASE("align_similarity recovers a known transform exactly") {
  const Shape2D from = random_shape(68, 3);
  const auto truth = SimilarityTransform::from_scale_rotation(1.7, -0.8, 120.0, 33.0);
  const auto found = align_similarity(from, truth.apply(from));
  CHECK(found.a == Approx(truth.a).margin(1e-12));
  CHECK(found.b == Approx(truth.b).margin(1e-12));
  CHECK(found.tx == Approx(truth.tx).margin(1e-9));
  CHECK(found.ty == Approx(truth.ty).margin(1e-9));
}

TEST_CASE("mean_point_error is the mean Euclidean distance") {
  Shape2D a = Shape2D::Zero(2, 2);
  Shape2D b(2, 2);
  b << 3, 4, 0, 0;
  CHECK(mean_point_error(a, b) == Approx(2.5));
}
