#include "facetrack/fit/response_map_regressor_training.hpp"

#include <Eigen/Cholesky>
#include <string>

#include "facetrack/core/check.hpp"
#include "facetrack/core/error.hpp"
#include "facetrack/core/landmarks.hpp"

namespace facetrack {

void ResponseMapRegressorTrainingOptions::validate() const {
  if (scale < -1) throw Error("response map regressor: scale must be -1 (the finest) or a scale's index");
  if (window < 1 || window > 31 || window % 2 == 0)
    throw Error("response map regressor: the window must be odd, in [1, 31]");
  if (!(ridge > 0.0)) throw Error("response map regressor: ridge must be positive");
  if (!(max_fit_error > 0.0)) throw Error("response map regressor: max_fit_error must be positive");
}

namespace {

// Mean landmark distance of offsets (x0 y0 x1 y1 ...), as a fraction of `inter_ocular`.
double mean_distance(const Eigen::VectorXf& offsets, double inter_ocular) {
  const Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, 2, Eigen::RowMajor>> points(offsets.data(),
                                                                                           offsets.size() / 2, 2);
  return points.rowwise().norm().mean() / inter_ocular;
}

}  // namespace

ResponseMapTrainingRow response_map_training_row(const cv::Mat& gray, const Shape2D& fit, const Shape2D& truth,
                                                 const PatchExperts& experts, const ShapeModel& shape_model,
                                                 int scale, int window) {
  FACETRACK_CHECK(fit.rows() == truth.rows());
  ResponseMapTrainingRow row;
  row.features = response_map_features(gray, fit, experts, shape_model, scale, window);
  const Shape2D fit_in_frame = row.features.image_to_frame.apply(fit);
  const Shape2D truth_in_frame = row.features.image_to_frame.apply(truth);
  row.offsets.resize(2 * fit.rows());
  for (int i = 0; i < fit.rows(); ++i) {
    row.offsets(2 * i) = static_cast<float>(truth_in_frame(i, 0) - fit_in_frame(i, 0));
    row.offsets(2 * i + 1) = static_cast<float>(truth_in_frame(i, 1) - fit_in_frame(i, 1));
  }
  row.fit_error = mean_distance(row.offsets, ibug68::inter_ocular_distance(truth_in_frame));
  return row;
}

ResponseMapRegressor train_response_map_regressor(const std::vector<ResponseMapTrainingRow>& rows, int scale,
                                                  const ResponseMapRegressorTrainingOptions& options,
                                                  ResponseMapRegressorSummary* summary) {
  options.validate();
  std::vector<const ResponseMapTrainingRow*> used;
  for (const ResponseMapTrainingRow& row : rows)
    if (row.fit_error <= options.max_fit_error) used.push_back(&row);
  if (used.empty()) throw Error("response map regressor: no training fit within max_fit_error of its truth");
  const Eigen::Index features = used.front()->features.values.size(), outputs = used.front()->offsets.size();
  const auto n = static_cast<double>(used.size());
  for (const ResponseMapTrainingRow* row : used)
    if (row->features.values.size() != features || row->offsets.size() != outputs)
      throw Error("response map regressor: the training rows differ in size");

  // Ridge regression on centred rows: (X'X + lambda I) B = X'Y, lambda relative to the mean of
  // X'X's diagonal; the bias then maps the means onto each other.
  Eigen::VectorXd feature_mean = Eigen::VectorXd::Zero(features), offset_mean = Eigen::VectorXd::Zero(outputs);
  for (const ResponseMapTrainingRow* row : used) {
    feature_mean += row->features.values.cast<double>() / n;
    offset_mean += row->offsets.cast<double>() / n;
  }
  Eigen::MatrixXd x(static_cast<Eigen::Index>(used.size()), features), y(x.rows(), outputs);
  for (Eigen::Index r = 0; r < x.rows(); ++r) {
    x.row(r) = used[static_cast<std::size_t>(r)]->features.values.cast<double>().transpose() - feature_mean.transpose();
    y.row(r) = used[static_cast<std::size_t>(r)]->offsets.cast<double>().transpose() - offset_mean.transpose();
  }
  Eigen::MatrixXd normal = Eigen::MatrixXd::Zero(features, features);
  normal.selfadjointView<Eigen::Lower>().rankUpdate(x.transpose());
  const double lambda = options.ridge * normal.trace() / static_cast<double>(features);
  normal.diagonal().array() += lambda;
  const Eigen::MatrixXd b = normal.selfadjointView<Eigen::Lower>().ldlt().solve(x.transpose() * y);

  Eigen::MatrixXf weights(features + 1, outputs);
  weights.topRows(features) = b.cast<float>();
  weights.row(features) = (offset_mean.transpose() - feature_mean.transpose() * b).cast<float>();
  ResponseMapRegressor regressor(scale, options.window, std::move(weights), static_cast<int>(used.size()));
  if (summary) {
    *summary = {};
    summary->training_fits = static_cast<int>(used.size());
    summary->left_out = static_cast<int>(rows.size() - used.size());
    for (const ResponseMapTrainingRow* row : used) {
      const double inter_ocular = mean_distance(row->offsets, 1.0) / std::max(row->fit_error, 1e-12);
      summary->nme_before += row->fit_error / n;
      summary->nme_after += mean_distance(row->offsets - regressor.offsets(row->features), inter_ocular) / n;
    }
  }
  return regressor;
}

}  // namespace facetrack
