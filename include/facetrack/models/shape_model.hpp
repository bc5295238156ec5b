#pragma once
// The point distribution model (PDM) of the paper's eq. 1-2: s = F(s0 + S p; q).
//
// The mean s0 lives in a normalised frame (centred on the origin, unit RMS radius). The basis
// columns are orthonormal and orthogonal to the similarity motions of the mean, so that the
// pose q (a SimilarityTransform) and the non-rigid parameters p are uniquely determined by a
// shape and project() recovers a model-generated shape exactly.

#include <Eigen/Core>
#include <cstdint>

#include "facetrack/core/geometry.hpp"
#include "facetrack/core/section_tag.hpp"

namespace facetrack {

class ModelFile;

// A shape explained by the model: parameters p and pose q.
struct ShapeParameters {
  Eigen::VectorXd params;
  SimilarityTransform pose;
};

class ShapeModel {
 public:
  ShapeModel() = default;
  // mean: 2N; basis: 2N x n with orthonormal columns; eigenvalues: n, descending, positive.
  // training_shapes and variance_fraction describe how it was made (for summaries).
  ShapeModel(Eigen::VectorXd mean, Eigen::MatrixXd basis, Eigen::VectorXd eigenvalues, double variance_fraction = 0.0,
             int training_shapes = 0);

  int num_points() const { return static_cast<int>(mean_.size() / 2); }
  int num_modes() const { return static_cast<int>(basis_.cols()); }
  const Eigen::VectorXd& mean() const { return mean_; }
  const Eigen::MatrixXd& basis() const { return basis_; }
  const Eigen::VectorXd& eigenvalues() const { return eigenvalues_; }
  double variance_fraction() const { return variance_fraction_; }
  int training_shapes() const { return training_shapes_; }

  Shape2D mean_shape() const;
  // F(s0 + S p; q). `params` may be shorter than num_modes() (missing modes are zero).
  Shape2D instance(const Eigen::VectorXd& params, const SimilarityTransform& pose = {}) const;
  // The pose and parameters that best explain `shape` (alternating closed-form solves, at most
  // `iterations`). Parameters are not clamped; see clamp().
  ShapeParameters project(const Shape2D& shape, int iterations = 10) const;
  // Each p_i limited to +- max_sd * sqrt(lambda_i).
  Eigen::VectorXd clamp(const Eigen::VectorXd& params, double max_sd = 3.0) const;

  bool empty() const { return mean_.size() == 0; }

  static constexpr SectionTag kSectionTag = make_tag("SHAP");
  static constexpr std::uint32_t kSectionVersion = 1;
  void write(ModelFile& file) const;              // section kSectionTag
  static ShapeModel read(const ModelFile& file);  // throws Error if missing or malformed

 private:
  Eigen::VectorXd mean_;
  Eigen::MatrixXd basis_;
  Eigen::VectorXd eigenvalues_;
  double variance_fraction_ = 0.0;
  int training_shapes_ = 0;
};

// The four similarity motions of `shape` (scale, rotation, x and y translation) as an
// orthonormal 2N x 4 basis.
Eigen::MatrixXd similarity_basis(const Eigen::VectorXd& shape);

}  // namespace facetrack
