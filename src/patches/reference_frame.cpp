#include "facetrack/patches/reference_frame.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "facetrack/core/landmarks.hpp"
#include "facetrack/models/shape_model.hpp"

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
  // Only the part of the image that the frame covers is needed: cut it out first (with a margin
  // for the smoothing below), so that the cost does not grow with the photo's size.
  const SimilarityTransform frame_to_image = t.inverse();
  double x0 = image.cols, y0 = image.rows, x1 = 0.0, y1 = 0.0;
  for (const auto& corner : {Eigen::Vector2d(0, 0), Eigen::Vector2d(size.width, 0), Eigen::Vector2d(0, size.height),
                             Eigen::Vector2d(size.width, size.height)}) {
    const Eigen::Vector2d p = frame_to_image.apply(corner);
    x0 = std::min(x0, p.x());
    y0 = std::min(y0, p.y());
    x1 = std::max(x1, p.x());
    y1 = std::max(y1, p.y());
  }
  const double margin = 8.0 / std::max(t.scale(), 1e-9) + 4.0;  // 8 frame pixels of context
  const cv::Rect covered(
      cv::Point(static_cast<int>(std::floor(x0 - margin)), static_cast<int>(std::floor(y0 - margin))),
      cv::Point(static_cast<int>(std::ceil(x1 + margin)), static_cast<int>(std::ceil(y1 + margin))));
  const cv::Rect roi = covered & cv::Rect(0, 0, image.cols, image.rows);
  cv::Mat source = image;
  SimilarityTransform remaining = t;
  if (roi.area() > 0 && roi.area() < image.cols * image.rows) {
    source = image(roi);
    // Frame coordinates from ROI pixels u: t(u + roi origin).
    remaining.tx += t.a * roi.x - t.b * roi.y;
    remaining.ty += t.b * roi.x + t.a * roi.y;
  }
  // Bilinear sampling aliases when it shrinks by more than 2x (faces in photos are often 3-5x
  // larger than the frame), so first halve the image with Gaussian smoothing (cv::pyrDown,
  // whose pixel i sits at the source's 2i) until the rest of the shrink is less than 2x.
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
