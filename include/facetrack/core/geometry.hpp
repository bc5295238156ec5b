#pragma once
// 2D shapes and similarity transforms.
//
// A Shape2D is an N x 2 matrix, one landmark per row, stored row-major so that its memory is
// the interleaved vector (x0, y0, x1, y1, ...) used by the PCA models (see as_vector()).
// Coordinates are 0-based pixel centres: pixel (0, 0) covers [-0.5, 0.5]^2.

#include <Eigen/Core>
#include <array>
#include <vector>

namespace facetrack {

using Shape2D = Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>;

// The shape's coordinates as one 2N vector (x0, y0, x1, y1, ...), without copying.
inline Eigen::Map<const Eigen::VectorXd> as_vector(const Shape2D& shape) {
  return {shape.data(), shape.size()};
}
inline Eigen::Map<Eigen::VectorXd> as_vector(Shape2D& shape) {
  return {shape.data(), shape.size()};
}
// The inverse: a 2N vector viewed as N x 2 points (copied).
Shape2D as_shape(const Eigen::VectorXd& coordinates);

// The 2D similarity of the paper's eq. 2:  x' = [a -b; b a] x + t,  with a = s cos(theta),
// b = s sin(theta). The identity is a = 1, b = 0, t = 0.
struct SimilarityTransform {
  double a = 1.0;
  double b = 0.0;
  double tx = 0.0;
  double ty = 0.0;

  static SimilarityTransform from_scale_rotation(double scale, double radians, double tx, double ty);
  double scale() const;
  double rotation() const;  // radians
  Eigen::Vector2d apply(const Eigen::Vector2d& point) const;
  Shape2D apply(const Shape2D& shape) const;
  SimilarityTransform inverse() const;
  // (this * other)(x) == this(other(x))
  SimilarityTransform operator*(const SimilarityTransform& other) const;
};

// The similarity T minimising sum_i |T(from_i) - to_i|^2 (closed form; Umeyama without
// reflection). Both shapes must have the same number of points, at least two distinct.
SimilarityTransform align_similarity(const Shape2D& from, const Shape2D& to);

Eigen::RowVector2d centroid(const Shape2D& shape);

// Mean point-to-point distance between two shapes of the same size.
double mean_point_error(const Shape2D& a, const Shape2D& b);

// Three point indices.
using Triangle = std::array<int, 3>;

// Delaunay triangulation of the points (OpenCV's Subdiv2D), at any scale: every triangle has
// (b - a) x (c - a) > 0 in the points' own coordinates (counter-clockwise with y up, clockwise on
// screen with y down), starts at its smallest index, and the list is sorted, so that the same
// points always give the same list. Degenerate (collinear) triangles are left out.
std::vector<Triangle> delaunay_triangulation(const Shape2D& points);

}  // namespace facetrack
