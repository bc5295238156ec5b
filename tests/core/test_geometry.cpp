#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "facetrack/core/geometry.hpp"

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

namespace {
// Points on the convex hull (Andrew's monotone chain), to count the triangles a triangulation
// must have: 2n - 2 - h for n points in general position with h on the hull.
int hull_size(const Shape2D& points) {
  std::vector<Eigen::Vector2d> p;
  for (Eigen::Index i = 0; i < points.rows(); ++i) p.emplace_back(points.row(i));
  std::sort(p.begin(), p.end(),
            [](const auto& a, const auto& b) { return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y()); });
  auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
  };
  std::vector<Eigen::Vector2d> hull(2 * p.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], p[i]) <= 0) --k;
    hull[k++] = p[i];
  }
  for (std::size_t i = p.size() - 1, lower = k + 1; i-- > 0;) {
    while (k >= lower && cross(hull[k - 2], hull[k - 1], p[i]) <= 0) --k;
    hull[k++] = p[i];
  }
  return static_cast<int>(k) - 1;
}
}  // namespace

TEST_CASE("delaunay_triangulation: every triangle once, positively oriented, the same at any scale") {
  const Shape2D points = random_shape(40, 7);
  const std::vector<Triangle> triangles = delaunay_triangulation(points);
  CHECK(static_cast<int>(triangles.size()) == 2 * 40 - 2 - hull_size(points));
  for (const Triangle& t : triangles) {
    const Eigen::Vector2d a = points.row(t[0]), b = points.row(t[1]), c = points.row(t[2]);
    CHECK((b - a).x() * (c - a).y() - (b - a).y() * (c - a).x() > 0);
    CHECK(t[0] < t[1]);
    CHECK(t[0] < t[2]);
  }
  // Metres (an avatar's landmarks) and large pixel coordinates give the same list: the points
  // are mapped to a fixed box before OpenCV's integer-cornered subdivision sees them.
  for (const double scale : {1e-3, 1e4}) {
    const Shape2D moved = (points * scale).rowwise() + Eigen::RowVector2d(3.0 * scale, -7.0 * scale);
    CHECK(delaunay_triangulation(moved) == triangles);
  }
}
