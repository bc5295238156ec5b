#include "facetrack/models/shape_model_training.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>

#include "facetrack/core/error.hpp"
#include "facetrack/core/landmarks.hpp"

namespace facetrack {

void ShapeModelTrainingOptions::validate() const {
  if (!(variance_fraction > 0.0 && variance_fraction <= 1.0))
    throw Error("shape model: variance_fraction must be in (0, 1]");
  if (max_modes < 0) throw Error("shape model: max_modes must be >= 0");
  if (procrustes_iterations < 1) throw Error("shape model: procrustes_iterations must be >= 1");
}

namespace {

// Centred on the origin with unit RMS radius.
Shape2D normalised(const Shape2D& shape) {
  Shape2D centred = shape.rowwise() - centroid(shape);
  const double rms = std::sqrt(centred.squaredNorm() / static_cast<double>(shape.rows()));
  return centred / rms;
}

}  // namespace

std::vector<Shape2D> procrustes_align(const std::vector<Shape2D>& shapes, Shape2D& mean, int iterations,
                                      double tolerance) {
  std::vector<Shape2D> aligned;
  aligned.reserve(shapes.size());
  for (const auto& s : shapes) aligned.push_back(normalised(s));
  mean = aligned.front();
  for (int it = 0; it < iterations; ++it) {
    for (auto& s : aligned) s = align_similarity(s, mean).apply(s);
    Shape2D next = Shape2D::Zero(mean.rows(), 2);
    for (const auto& s : aligned) next += s;
    next /= static_cast<double>(aligned.size());
    // Keep the mean's orientation fixed to the previous one, so the iteration cannot drift.
    next = normalised(next);
    next = align_similarity(next, mean).apply(next);
    next = normalised(next);
    const double change = (next - mean).norm();
    mean = next;
    if (change < tolerance) break;
  }
  for (auto& s : aligned) s = align_similarity(s, mean).apply(s);
  return aligned;
}

ShapeModel train_shape_model(const std::vector<Shape2D>& input, const ShapeModelTrainingOptions& options) {
  options.validate();
  if (input.size() < 2) throw Error("shape model: need at least two training shapes");
  const Eigen::Index points = input.front().rows();
  for (const auto& s : input)
    if (s.rows() != points) throw Error("shape model: training shapes have different numbers of points");

  std::vector<Shape2D> shapes = input;
  if (options.mirroring.enabled) {
    if (points != ibug68::kNumPoints) throw Error("shape model: mirroring needs iBUG-68 shapes");
    for (const auto& s : input) shapes.push_back(mirror_shape(s, 0, options.mirroring.label_x_offset));
  }

  Shape2D mean_shape;
  const std::vector<Shape2D> aligned =
      procrustes_align(shapes, mean_shape, options.procrustes_iterations, options.procrustes_tolerance);
  const Eigen::VectorXd mean = as_vector(mean_shape);

  // Deviations from the mean with the similarity motions of the mean projected out (the tangent
  // space): what is left is non-rigid deformation only, so pose and parameters separate.
  const Eigen::MatrixXd rigid = similarity_basis(mean);
  Eigen::MatrixXd deviations(2 * points, static_cast<Eigen::Index>(aligned.size()));
  for (std::size_t i = 0; i < aligned.size(); ++i) {
    const Eigen::VectorXd d = as_vector(aligned[i]) - mean;
    deviations.col(static_cast<Eigen::Index>(i)) = d - rigid * (rigid.transpose() * d);
  }
  const Eigen::MatrixXd covariance = deviations * deviations.transpose() / static_cast<double>(aligned.size() - 1);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(covariance);
  // Eigen sorts ascending; we want descending.
  const Eigen::VectorXd values = eigen.eigenvalues().reverse();
  const Eigen::MatrixXd vectors = eigen.eigenvectors().rowwise().reverse();

  const double total = values.cwiseMax(0.0).sum();
  int modes = 0;
  double kept = 0.0;
  while (modes < values.size() && values(modes) > 1e-12 * total && kept < options.variance_fraction * total) {
    kept += values(modes);
    ++modes;
  }
  if (options.max_modes > 0) modes = std::min(modes, options.max_modes);
  kept = values.head(modes).sum();
  if (modes == 0) throw Error("shape model: the training shapes do not vary");

  Eigen::MatrixXd basis = vectors.leftCols(modes);
  // Re-orthogonalise against the rigid motions (numerical hygiene).
  basis -= rigid * (rigid.transpose() * basis);
  for (int j = 0; j < modes; ++j) basis.col(j).normalize();
  return ShapeModel(mean, basis, values.head(modes), kept / total, static_cast<int>(shapes.size()));
}

}  // namespace facetrack
