#include "facetrack/track/drawing.hpp"

#include <algorithm>
#include <opencv2/imgproc.hpp>

#include "facetrack/core/landmarks.hpp"

namespace facetrack {

void draw_landmarks(cv::Mat& bgr, const Shape2D& shape, const cv::Scalar& colour) {
  if (shape.rows() != ibug68::kNumPoints) return;
  const double size = std::max(ibug68::inter_ocular_distance(shape), 1.0);
  const int thickness = std::max(1, static_cast<int>(size / 60));
  auto point = [&](int i) { return cv::Point2d(shape(i, 0), shape(i, 1)); };
  // (first, last, closed) runs of the markup.
  const int runs[][3] = {{0, 16, 0},  {17, 21, 0}, {22, 26, 0}, {27, 30, 0}, {31, 35, 0},
                         {36, 41, 1}, {42, 47, 1}, {48, 59, 1}, {60, 67, 1}};
  constexpr int kShift = 4;  // sub-pixel drawing
  auto fixed = [](const cv::Point2d& p) {
    return cv::Point(cvRound(p.x * (1 << kShift)), cvRound(p.y * (1 << kShift)));
  };
  for (const auto& r : runs) {
    for (int i = r[0]; i < r[1]; ++i)
      cv::line(bgr, fixed(point(i)), fixed(point(i + 1)), colour, thickness, cv::LINE_AA, kShift);
    if (r[2]) cv::line(bgr, fixed(point(r[1])), fixed(point(r[0])), colour, thickness, cv::LINE_AA, kShift);
  }
  for (int i = 0; i < shape.rows(); ++i)
    cv::circle(bgr, fixed(point(i)), thickness * (1 << kShift) + (1 << kShift), cv::Scalar(0, 0, 255), cv::FILLED,
               cv::LINE_AA, kShift);
}

}  // namespace facetrack
