#include "response_targets.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>

namespace facetrack::detail {

namespace {

// Offset of a parabola's vertex through (-1, a), (0, b), (1, c), limited to half a pixel.
double parabola_vertex(double a, double b, double c) {
  const double d = a - 2.0 * b + c;
  if (d >= -1e-12) return 0.0;  // not a maximum
  return std::clamp(0.5 * (a - c) / d, -0.5, 0.5);
}

}  // namespace

GaussianTarget gaussian_target(const ResponseMap& map, bool subpixel) {
  const cv::Mat& p = map.probability;
  // The first largest value in row-major order, as cv::minMaxLoc finds it (without its
  // dispatch, which costs more than a 7 x 7 map).
  cv::Point peak(0, 0);
  float largest = p.at<float>(0, 0);
  for (int r = 0; r < p.rows; ++r) {
    const float* row = p.ptr<float>(r);
    for (int c = 0; c < p.cols; ++c)
      if (row[c] > largest) {
        largest = row[c];
        peak = cv::Point(c, r);
      }
  }
  Eigen::Vector2d offset(peak.x, peak.y);
  if (subpixel) {
    if (peak.x > 0 && peak.x < p.cols - 1)
      offset.x() += parabola_vertex(p.at<float>(peak.y, peak.x - 1), p.at<float>(peak.y, peak.x),
                                    p.at<float>(peak.y, peak.x + 1));
    if (peak.y > 0 && peak.y < p.rows - 1)
      offset.y() += parabola_vertex(p.at<float>(peak.y - 1, peak.x), p.at<float>(peak.y, peak.x),
                                    p.at<float>(peak.y + 1, peak.x));
  }
  double xx = 0.0, xy = 0.0, yy = 0.0, total = 0.0;
  for (int r = 0; r < p.rows; ++r) {
    const float* row = p.ptr<float>(r);
    const double dy = r - offset.y();
    for (int c = 0; c < p.cols; ++c) {
      const double w = row[c], dx = c - offset.x();
      xx += w * dx * dx;
      xy += w * dx * dy;
      yy += w * dy * dy;
      total += w;
    }
  }
  Eigen::Matrix2d covariance;
  covariance << xx, xy, xy, yy;
  if (total > 0.0) covariance /= total;
  return {map.origin + offset, covariance};
}

Eigen::Vector2d mean_shift_target(const ResponseMap& map, const Eigen::Vector2d& x, double sigma) {
  const cv::Mat& p = map.probability;
  const double inv = -0.5 / (sigma * sigma);
  const Eigen::Vector2d local = x - map.origin;
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  double total = 0.0;
  for (int r = 0; r < p.rows; ++r) {
    const double dy = r - local.y();
    for (int c = 0; c < p.cols; ++c) {
      const double dx = c - local.x();
      const double w = p.at<float>(r, c) * std::exp(inv * (dx * dx + dy * dy));
      sum += w * Eigen::Vector2d(c, r);
      total += w;
    }
  }
  if (total <= 1e-300) return x;
  return map.origin + sum / total;
}

double probability_at(const ResponseMap& map, const Eigen::Vector2d& x) {
  const Eigen::Vector2d local = x - map.origin;
  const int c = static_cast<int>(std::lround(local.x())), r = static_cast<int>(std::lround(local.y()));
  if (r < 0 || c < 0 || r >= map.probability.rows || c >= map.probability.cols) return 0.0;
  return map.probability.at<float>(r, c);
}

}  // namespace facetrack::detail
