#include "facetrack/fit/response_map_regressor.hpp"

#include "facetrack/core/byte_io.hpp"
#include "facetrack/core/check.hpp"
#include "facetrack/core/error.hpp"
#include "facetrack/core/model_file.hpp"

namespace facetrack {

namespace {
constexpr int kMaxScales = 16;
constexpr int kMaxWindow = 31;
}  // namespace

ResponseMapFeatures response_map_features(const cv::Mat& gray, const Shape2D& shape, const PatchExperts& experts,
                                          const ShapeModel& shape_model, int scale, int window) {
  FACETRACK_CHECK(scale >= 0 && scale < experts.num_scales() && window % 2 == 1);
  FACETRACK_CHECK(shape.rows() == experts.num_landmarks());
  const ReferenceFrame& frame = experts.scale(scale).frame;
  ResponseMapFeatures features;
  features.image_to_frame = frame.image_to_frame(align_similarity(shape_model.mean_shape(), shape));
  const std::vector<cv::Mat> channels =
      patch_channels(frame.warp(gray, features.image_to_frame), experts.num_channels());
  const Shape2D in_frame = features.image_to_frame.apply(shape);
  const int cells = window * window;
  features.values.resize(static_cast<Eigen::Index>(shape.rows()) * cells);
  for (int i = 0; i < shape.rows(); ++i) {
    const cv::Mat map = experts.response(channels, scale, i, in_frame.row(i).transpose(), window).probability;
    // Normalised, so that the regression reads where the expert's belief lies, not how sure the
    // calibration is of this face as a whole (which the fit's confidence already says).
    const double total = cv::sum(map)[0] + 1e-9;
    for (int k = 0; k < cells; ++k)
      features.values(i * cells + k) = static_cast<float>(map.at<float>(k / window, k % window) / total);
  }
  return features;
}

ResponseMapRegressor::ResponseMapRegressor(int scale, int window, Eigen::MatrixXf weights, int training_fits)
    : scale_(scale), window_(window), weights_(std::move(weights)), training_fits_(training_fits) {
  FACETRACK_CHECK(scale_ >= 0 && window_ >= 1 && window_ % 2 == 1 && weights_.cols() % 2 == 0 &&
                  weights_.rows() == num_features(num_points(), window_) + 1);
}

Eigen::VectorXf ResponseMapRegressor::offsets(const ResponseMapFeatures& features) const {
  FACETRACK_CHECK(!empty() && features.values.size() + 1 == weights_.rows());
  const Eigen::Index n = features.values.size();
  return weights_.topRows(n).transpose() * features.values + weights_.row(n).transpose();
}

Shape2D ResponseMapRegressor::correct(const cv::Mat& gray, const Shape2D& shape, const PatchExperts& experts,
                                      const ShapeModel& shape_model) const {
  FACETRACK_CHECK(shape.rows() == num_points() && scale_ < experts.num_scales());
  const ResponseMapFeatures features = response_map_features(gray, shape, experts, shape_model, scale_, window_);
  const Eigen::VectorXf d = offsets(features);
  Shape2D in_frame = features.image_to_frame.apply(shape);
  for (int i = 0; i < shape.rows(); ++i) {
    in_frame(i, 0) += d(2 * i);
    in_frame(i, 1) += d(2 * i + 1);
  }
  return features.image_to_frame.inverse().apply(in_frame);
}

void ResponseMapRegressor::write(ModelFile& file) const {
  FACETRACK_CHECK(!empty());
  ByteWriter out;
  out.i32(scale_);
  out.i32(window_);
  out.i32(training_fits_);
  out.matrix_f32(weights_);
  file.add(kSectionTag, kSectionVersion, out);
}

ResponseMapRegressor ResponseMapRegressor::read(const ModelFile& file) {
  ByteReader in = file.reader(kSectionTag, kSectionVersion);
  const int scale = in.i32();
  const int window = in.i32();
  const int training_fits = in.i32();
  if (scale < 0 || scale >= kMaxScales) in.fail("corrupt (bad patch scale)");
  if (window < 1 || window > kMaxWindow || window % 2 == 0) in.fail("corrupt (bad window)");
  if (training_fits < 0) in.fail("corrupt (negative training count)");
  Eigen::MatrixXf weights = in.matrix_f32();
  in.expect_end();
  if (weights.cols() < 2 || weights.cols() % 2 != 0 ||
      weights.rows() != num_features(static_cast<int>(weights.cols()) / 2, window) + 1)
    in.fail("corrupt (the weights do not match the landmarks and the window)");
  return ResponseMapRegressor(scale, window, std::move(weights), training_fits);
}

}  // namespace facetrack
