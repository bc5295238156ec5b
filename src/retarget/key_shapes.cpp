#include <Eigen/Dense>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>

#include "facetrack/core/error.hpp"
#include "facetrack/core/geometry.hpp"
#include "facetrack/retarget/key_shapes.hpp"

namespace facetrack {

Points3D KeyShapes::evaluate(const Eigen::VectorXd& coefficients) const {
  if (coefficients.size() != num_shapes())
    throw Error("key shapes: " + std::to_string(coefficients.size()) + " coefficients for " +
                std::to_string(num_shapes()) + " shapes");
  Points3D shape = neutral;
  for (int j = 0; j < num_shapes(); ++j) shape += coefficients(j) * deltas[static_cast<std::size_t>(j)];
  return shape;
}

void DeformationTransferOptions::validate() const {
  if (!(anchor_weight > 0)) throw Error("deformation transfer: anchor_weight must be positive");
}

std::vector<MeshTriangle> landmark_triangulation(const Points3D& landmarks) {
  // Delaunay of the frontal (x, y) projection; with y up, its triangles are counter-clockwise
  // seen from the front (+z).
  const Shape2D frontal = landmarks.leftCols<2>();
  std::vector<MeshTriangle> triangles;
  for (const Triangle& tri : delaunay_triangulation(frontal))
    if (!std::all_of(tri.begin(), tri.end(), [](int i) { return i >= 60 && i < 68; }))  // inside the mouth
      triangles.push_back(tri);
  return triangles;
}

namespace {

// Sumner and Popovic's frame of a triangle: its two edges and the normal scaled by
// 1/sqrt(|e1 x e2|), so that the frame's third column scales like the edges.
Eigen::Matrix3d triangle_frame(const Points3D& mesh, const MeshTriangle& t) {
  const Eigen::Vector3d e1 = (mesh.row(t[1]) - mesh.row(t[0])).transpose();
  const Eigen::Vector3d e2 = (mesh.row(t[2]) - mesh.row(t[0])).transpose();
  const Eigen::Vector3d cross = e1.cross(e2);
  Eigen::Matrix3d frame;
  frame << e1, e2, cross / std::sqrt(std::max(cross.norm(), 1e-300));
  return frame;
}

double rms_radius(const Points3D& mesh) {
  const Points3D centred = mesh.rowwise() - mesh.colwise().mean();
  return std::sqrt(centred.squaredNorm() / static_cast<double>(mesh.rows()));
}

}  // namespace

std::vector<Points3D> deformation_transfer(const Points3D& source_neutral, const std::vector<Points3D>& source_deformed,
                                           const Points3D& target_neutral, const std::vector<MeshTriangle>& triangles,
                                           const DeformationTransferOptions& options) {
  options.validate();
  const Eigen::Index n = source_neutral.rows();
  if (target_neutral.rows() != n)
    throw Error("deformation transfer: the source has " + std::to_string(n) + " vertices, the target " +
                std::to_string(target_neutral.rows()));
  if (triangles.empty()) throw Error("deformation transfer: no triangles");
  for (const auto& t : triangles)
    for (int i : t)
      if (i < 0 || i >= n) throw Error("deformation transfer: triangle vertex " + std::to_string(i) + " out of range");
  for (const auto& d : source_deformed)
    if (d.rows() != n) throw Error("deformation transfer: a deformed source mesh has a different vertex count");

  // G maps vertex positions to the two edge vectors of every triangle (one row per edge).
  const Eigen::Index edges = 2 * static_cast<Eigen::Index>(triangles.size());
  std::vector<Eigen::Triplet<double>> entries;
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    for (int e = 0; e < 2; ++e) {
      const auto row = static_cast<Eigen::Index>(2 * t + static_cast<std::size_t>(e));
      entries.emplace_back(row, triangles[t][static_cast<std::size_t>(e + 1)], 1.0);
      entries.emplace_back(row, triangles[t][0], -1.0);
    }
  }
  Eigen::SparseMatrix<double> g(edges, n);
  g.setFromTriplets(entries.begin(), entries.end());
  Eigen::SparseMatrix<double> normal = g.transpose() * g;
  // The anchor, relative to the mean diagonal of G^T G, makes the system definite.
  const double anchor = options.anchor_weight * normal.diagonal().mean();
  Eigen::SparseMatrix<double> identity(n, n);
  identity.setIdentity();
  normal += anchor * identity;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(normal);
  if (solver.info() != Eigen::Success) throw Error("deformation transfer: the triangulation is degenerate");

  // Each source triangle's frame inverse, and the target's neutral edges.
  std::vector<Eigen::Matrix3d> source_inverse(triangles.size());
  std::vector<Eigen::Matrix<double, 3, 2>> target_edges(triangles.size());
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    source_inverse[t] = triangle_frame(source_neutral, triangles[t]).inverse();
    target_edges[t] = triangle_frame(target_neutral, triangles[t]).leftCols<2>();
  }
  const double size_ratio = rms_radius(target_neutral) / rms_radius(source_neutral);

  std::vector<Points3D> result(source_deformed.size());
#pragma omp parallel for schedule(dynamic)
  for (long s = 0; s < static_cast<long>(source_deformed.size()); ++s) {
    const Points3D& deformed = source_deformed[static_cast<std::size_t>(s)];
    Eigen::MatrixXd wanted(edges, 3);  // the target's deformed edges: D_t times its neutral edges
    for (std::size_t t = 0; t < triangles.size(); ++t) {
      const Eigen::Matrix3d gradient = triangle_frame(deformed, triangles[t]) * source_inverse[t];
      const Eigen::Matrix<double, 3, 2> e = gradient * target_edges[t];
      wanted.row(static_cast<Eigen::Index>(2 * t)) = e.col(0).transpose();
      wanted.row(static_cast<Eigen::Index>(2 * t + 1)) = e.col(1).transpose();
    }
    const Eigen::MatrixXd anchored = target_neutral + size_ratio * (deformed - source_neutral);
    const Eigen::MatrixXd rhs = g.transpose() * wanted + anchor * anchored;
    result[static_cast<std::size_t>(s)] = solver.solve(rhs);
  }
  return result;
}

void KeyShapeOptions::validate() const { deformation.validate(); }

KeyShapes make_key_shapes(const Avatar& avatar, const Points3D& user_neutral, const KeyShapeOptions& options) {
  options.validate();
  if (user_neutral.rows() != 68)
    throw Error("key shapes: the user's neutral shape has " + std::to_string(user_neutral.rows()) + " points");
  KeyShapes keys;
  keys.neutral = user_neutral;
  keys.names = avatar.names();
  if (options.expressions == ExpressionTransfer::Displacement) {
    for (int j = 0; j < avatar.num_blendshapes(); ++j) keys.deltas.push_back(avatar.landmark_delta(j));
    return keys;
  }
  const Points3D source = avatar.landmark_neutral();
  std::vector<Points3D> deformed;
  for (int j = 0; j < avatar.num_blendshapes(); ++j) deformed.push_back(source + avatar.landmark_delta(j));
  const std::vector<Points3D> transferred =
      deformation_transfer(source, deformed, user_neutral, landmark_triangulation(source), options.deformation);
  for (const auto& t : transferred) keys.deltas.push_back(t - user_neutral);
  return keys;
}

}  // namespace facetrack
