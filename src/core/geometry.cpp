#include "facetrack/core/geometry.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "facetrack/core/check.hpp"

namespace facetrack {

Shape2D as_shape(const Eigen::VectorXd& coordinates) {
  FACETRACK_CHECK(coordinates.size() % 2 == 0);
  Shape2D shape(coordinates.size() / 2, 2);
  as_vector(shape) = coordinates;
  return shape;
}

SimilarityTransform SimilarityTransform::from_scale_rotation(double scale, double radians, double tx, double ty) {
  return {scale * std::cos(radians), scale * std::sin(radians), tx, ty};
}

double SimilarityTransform::scale() const {
  return std::hypot(a, b);
}
double SimilarityTransform::rotation() const {
  return std::atan2(b, a);
}

Eigen::Vector2d SimilarityTransform::apply(const Eigen::Vector2d& p) const {
  return {a * p.x() - b * p.y() + tx, b * p.x() + a * p.y() + ty};
}

Shape2D SimilarityTransform::apply(const Shape2D& shape) const {
  Shape2D out(shape.rows(), 2);
  out.col(0) = a * shape.col(0) - b * shape.col(1);
  out.col(1) = b * shape.col(0) + a * shape.col(1);
  out.col(0).array() += tx;
  out.col(1).array() += ty;
  return out;
}

SimilarityTransform SimilarityTransform::inverse() const {
  const double d = a * a + b * b;
  FACETRACK_CHECK(d > 0.0);
  const double ia = a / d;
  const double ib = -b / d;
  return {ia, ib, -(ia * tx - ib * ty), -(ib * tx + ia * ty)};
}

SimilarityTransform SimilarityTransform::operator*(const SimilarityTransform& o) const {
  // [a -b; b a][oa -ob; ob oa] = [a*oa - b*ob, -(a*ob + b*oa); ...]
  const Eigen::Vector2d t = apply(Eigen::Vector2d(o.tx, o.ty));
  return {a * o.a - b * o.b, a * o.b + b * o.a, t.x(), t.y()};
}

Eigen::RowVector2d centroid(const Shape2D& shape) {
  return shape.colwise().mean();
}

SimilarityTransform align_similarity(const Shape2D& from, const Shape2D& to) {
  FACETRACK_CHECK(from.rows() == to.rows() && from.rows() >= 2);
  const Eigen::RowVector2d cf = centroid(from);
  const Eigen::RowVector2d ct = centroid(to);
  const Shape2D f = from.rowwise() - cf;
  const Shape2D t = to.rowwise() - ct;
  const double norm = f.squaredNorm();
  FACETRACK_CHECK(norm > 0.0);
  // Least squares for [a -b; b a]: a = sum(f.t)/|f|^2, b = sum(f x t)/|f|^2.
  const double a = (f.col(0).dot(t.col(0)) + f.col(1).dot(t.col(1))) / norm;
  const double b = (f.col(0).dot(t.col(1)) - f.col(1).dot(t.col(0))) / norm;
  SimilarityTransform result{a, b, 0.0, 0.0};
  const Eigen::Vector2d moved = result.apply(Eigen::Vector2d(cf.x(), cf.y()));
  result.tx = ct.x() - moved.x();
  result.ty = ct.y() - moved.y();
  return result;
}

double mean_point_error(const Shape2D& a, const Shape2D& b) {
  FACETRACK_CHECK(a.rows() == b.rows());
  return (a - b).rowwise().norm().mean();
}

std::vector<Triangle> delaunay_triangulation(const Shape2D& points) {
  // Subdiv2D works in float inside an integer rectangle: the points are mapped to [100, 1100]^2
  // first, so that neither rounding nor the rectangle depends on their own scale (metres for an
  // avatar, pixels for an image). The rectangle is far larger than the points because Subdiv2D
  // starts from three virtual vertices at three times its size: near ones would sit inside the
  // circumcircles of thin triangles on the hull and take their place.
  const Eigen::RowVector2d lo = points.colwise().minCoeff();
  const Eigen::RowVector2d hi = points.colwise().maxCoeff();
  const double scale = 1000.0 / std::max((hi - lo).maxCoeff(), 1e-12);
  const Shape2D mapped = ((points.rowwise() - lo) * scale).array() + 100.0;
  cv::Subdiv2D subdiv(cv::Rect(0, 0, 100000, 100000));
  for (Eigen::Index i = 0; i < mapped.rows(); ++i)
    subdiv.insert(cv::Point2f(static_cast<float>(mapped(i, 0)), static_cast<float>(mapped(i, 1))));

  auto index_of = [&](float x, float y) {
    for (Eigen::Index i = 0; i < mapped.rows(); ++i)
      if (std::abs(mapped(i, 0) - x) < 1e-2 && std::abs(mapped(i, 1) - y) < 1e-2) return static_cast<int>(i);
    return -1;
  };
  std::vector<cv::Vec6f> list;
  subdiv.getTriangleList(list);
  std::vector<Triangle> triangles;
  for (const auto& t : list) {
    Triangle tri{index_of(t[0], t[1]), index_of(t[2], t[3]), index_of(t[4], t[5])};
    if (tri[0] < 0 || tri[1] < 0 || tri[2] < 0) continue;  // touches Subdiv2D's outer vertices
    const Eigen::Vector2d a = mapped.row(tri[0]), b = mapped.row(tri[1]), c = mapped.row(tri[2]);
    const double cross = (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
    if (std::abs(cross) < 1e-6) continue;
    if (cross < 0) std::swap(tri[1], tri[2]);
    std::rotate(tri.begin(), std::min_element(tri.begin(), tri.end()), tri.end());
    triangles.push_back(tri);
  }
  std::sort(triangles.begin(), triangles.end());
  triangles.erase(std::unique(triangles.begin(), triangles.end()), triangles.end());
  return triangles;
}

}  // namespace facetrack
