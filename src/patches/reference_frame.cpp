#include "facetrack/reference_frame.hpp"

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "facetrack/landmarks.hpp"
#include "facetrack/shape_model.hpp"

namespace facetrack {

ReferenceFrame ReferenceFrame::make(const ShapeModel& model, double inter_ocular, int margin) {
  const Shape2D mean = model.mean_shape();
  const double scale = inter_ocular / ibug68::inter_ocular_distance(mean);
  const Eigen::RowVector2d lo = mean.colwise().minCoeff() * scale;
  const Eigen::RowVector2d hi = mean.colwise().maxCoeff() * scale;
  ReferenceFrame frame;
  frame.inter_ocular = inter_ocular;
  frame.model_to_frame = {scale, 0.0, margin - lo.x(), margin - lo.y()};
  frame.size = cv::Size(static_cast<int>(std::ceil(hi.x() - lo.x())) + 2 * margin,
                        static_cast<int>(std::ceil(hi.y() - lo.y())) + 2 * margin);
  return frame;
}

SimilarityTransform ReferenceFrame::image_to_frame(const SimilarityTransform& pose) const {
  return model_to_frame * pose.inverse();
}

cv::Mat ReferenceFrame::warp(const cv::Mat& image, const SimilarityTransform& t) const {
  // Bilinear sampling aliases when it shrinks by more than 2x (faces in photos are often 3-5x
  // larger than the frame), so first halve the image with Gaussian smoothing (cv::pyrDown,
  // whose pixel i sits at the source's 2i) until the rest of the shrink is less than 2x.
  cv::Mat source = image;
  SimilarityTransform remaining = t;
  while (remaining.scale() < 0.5 && source.cols >= 4 && source.rows >= 4) {
    cv::Mat half;
    cv::pyrDown(source, half);
    source = half;
    remaining.a *= 2.0;
    remaining.b *= 2.0;
  }
  const cv::Matx23d m(remaining.a, -remaining.b, remaining.tx, remaining.b, remaining.a, remaining.ty);
  cv::Mat out;
  cv::warpAffine(source, out, m, size, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  return out;
}

}  // namespace facetrack
