#include "facetrack/models/shape_model.hpp"

#include <Eigen/QR>
#include <algorithm>
#include <cmath>

#include "facetrack/core/check.hpp"
#include "facetrack/core/error.hpp"
#include "facetrack/core/model_file.hpp"

namespace facetrack {

namespace {}

ShapeModel::ShapeModel(Eigen::VectorXd mean, Eigen::MatrixXd basis, Eigen::VectorXd eigenvalues,
                       double variance_fraction, int training_shapes)
    : mean_(std::move(mean)),
      basis_(std::move(basis)),
      eigenvalues_(std::move(eigenvalues)),
      variance_fraction_(variance_fraction),
      training_shapes_(training_shapes) {
  FACETRACK_CHECK(mean_.size() % 2 == 0);
  FACETRACK_CHECK(basis_.rows() == mean_.size());
  FACETRACK_CHECK(eigenvalues_.size() == basis_.cols());
}

Shape2D ShapeModel::mean_shape() const {
  return as_shape(mean_);
}

Shape2D ShapeModel::instance(const Eigen::VectorXd& params, const SimilarityTransform& pose) const {
  FACETRACK_CHECK(params.size() <= num_modes());
  Eigen::VectorXd local = mean_;
  if (params.size() > 0) local += basis_.leftCols(params.size()) * params;
  return pose.apply(as_shape(local));
}

ShapeParameters ShapeModel::project(const Shape2D& shape, int iterations) const {
  FACETRACK_CHECK(shape.rows() == num_points());
  ShapeParameters result{Eigen::VectorXd::Zero(num_modes()), {}};
  for (int it = 0; it < iterations; ++it) {
    result.pose = align_similarity(instance(result.params), shape);
    const Shape2D local = result.pose.inverse().apply(shape);
    Eigen::VectorXd params = basis_.transpose() * (as_vector(local) - mean_);
    const double change = (params - result.params).norm();
    result.params = std::move(params);
    if (change < 1e-12) break;
  }
  result.pose = align_similarity(instance(result.params), shape);
  return result;
}

Eigen::VectorXd ShapeModel::clamp(const Eigen::VectorXd& params, double max_sd) const {
  FACETRACK_CHECK(params.size() <= num_modes());
  Eigen::VectorXd out = params;
  for (int i = 0; i < out.size(); ++i) {
    const double limit = max_sd * std::sqrt(eigenvalues_(i));
    out(i) = std::clamp(out(i), -limit, limit);
  }
  return out;
}

Eigen::MatrixXd similarity_basis(const Eigen::VectorXd& shape) {
  const Eigen::Index n = shape.size() / 2;
  Eigen::MatrixXd motions(shape.size(), 4);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double x = shape(2 * i), y = shape(2 * i + 1);
    motions.row(2 * i) << x, -y, 1.0, 0.0;
    motions.row(2 * i + 1) << y, x, 0.0, 1.0;
  }
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(motions);
  return qr.householderQ() * Eigen::MatrixXd::Identity(shape.size(), 4);
}

void ShapeModel::write(ModelFile& file) const {
  ByteWriter out;
  out.matrix_f64(mean_);
  out.matrix_f64(basis_);
  out.matrix_f64(eigenvalues_);
  out.f64(variance_fraction_);
  out.i32(training_shapes_);
  file.add(kSectionTag, kSectionVersion, out);
}

ShapeModel ShapeModel::read(const ModelFile& file) {
  ByteReader in = file.reader(kSectionTag, kSectionVersion);
  Eigen::MatrixXd mean = in.matrix_f64();
  Eigen::MatrixXd basis = in.matrix_f64();
  Eigen::MatrixXd eigenvalues = in.matrix_f64();
  const double variance_fraction = in.f64();
  const int training_shapes = in.i32();
  in.expect_end();
  if (mean.cols() != 1 || mean.rows() < 4 || mean.rows() % 2 != 0) in.fail("corrupt (bad mean shape size)");
  if (basis.rows() != mean.rows() || eigenvalues.cols() != 1 || eigenvalues.rows() != basis.cols())
    in.fail("corrupt (basis and eigenvalue sizes do not match the mean)");
  if ((eigenvalues.array() <= 0.0).any()) in.fail("corrupt (non-positive eigenvalue)");
  return ShapeModel(mean.col(0), basis, eigenvalues.col(0), variance_fraction, training_shapes);
}

}  // namespace facetrack
