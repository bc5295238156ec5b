#include "facetrack/geometry.hpp"

#include <cassert>
#include <cmath>

namespace facetrack {

Shape2D as_shape(const Eigen::VectorXd& coordinates) {
  assert(coordinates.size() % 2 == 0);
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
  assert(d > 0.0);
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
  assert(from.rows() == to.rows() && from.rows() >= 2);
  const Eigen::RowVector2d cf = centroid(from);
  const Eigen::RowVector2d ct = centroid(to);
  const Shape2D f = from.rowwise() - cf;
  const Shape2D t = to.rowwise() - ct;
  const double norm = f.squaredNorm();
  assert(norm > 0.0);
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
  assert(a.rows() == b.rows());
  return (a - b).rowwise().norm().mean();
}

}  // namespace facetrack
