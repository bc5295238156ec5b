#include "facetrack/models/piecewise_affine_warp.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "facetrack/core/check.hpp"
#include "facetrack/core/error.hpp"

namespace facetrack {

namespace {

// Barycentric coordinates of p in triangle (a, b, c); false for a degenerate triangle.
bool barycentric(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                 std::array<double, 3>& weights) {
  const Eigen::Vector2d v0 = b - a, v1 = c - a, v2 = p - a;
  const double det = v0.x() * v1.y() - v1.x() * v0.y();
  if (std::abs(det) < 1e-12) return false;
  const double l1 = (v2.x() * v1.y() - v1.x() * v2.y()) / det;
  const double l2 = (v0.x() * v2.y() - v2.x() * v0.y()) / det;
  weights = {1.0 - l1 - l2, l1, l2};
  return true;
}

bool inside(const std::array<double, 3>& w) {
  constexpr double kEps = 1e-9;
  return w[0] >= -kEps && w[1] >= -kEps && w[2] >= -kEps;
}

Eigen::Vector2d point(const Shape2D& shape, int i) {
  return shape.row(i).transpose();
}

// Bilinear interpolation over the pixels where `valid` is set only (weights renormalised), so
// that values outside the frame's hull do not bleed into its edge.
float bilinear_within(const cv::Mat& image, const cv::Mat& valid, double x, double y) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  const double fx = x - x0, fy = y - y0;
  double sum = 0.0, weight = 0.0;
  for (int dy = 0; dy <= 1; ++dy) {
    for (int dx = 0; dx <= 1; ++dx) {
      const int xx = x0 + dx, yy = y0 + dy;
      if (xx < 0 || yy < 0 || xx >= image.cols || yy >= image.rows || !valid.at<std::uint8_t>(yy, xx)) continue;
      const double w = (dx ? fx : 1.0 - fx) * (dy ? fy : 1.0 - fy);
      sum += w * image.at<float>(yy, xx);
      weight += w;
    }
  }
  return weight > 1e-9 ? static_cast<float>(sum / weight) : 0.0f;
}

}  // namespace

float bilinear(const cv::Mat& image, double x, double y) {
  FACETRACK_CHECK(image.channels() == 1 && (image.depth() == CV_8U || image.depth() == CV_32F));
  x = std::clamp(x, 0.0, static_cast<double>(image.cols - 1));
  y = std::clamp(y, 0.0, static_cast<double>(image.rows - 1));
  const int x0 = std::min(static_cast<int>(x), image.cols - 2 < 0 ? 0 : image.cols - 2);
  const int y0 = std::min(static_cast<int>(y), image.rows - 2 < 0 ? 0 : image.rows - 2);
  const int x1 = std::min(x0 + 1, image.cols - 1);
  const int y1 = std::min(y0 + 1, image.rows - 1);
  const double fx = x - x0, fy = y - y0;
  auto at = [&image](int yy, int xx) -> double {
    return image.depth() == CV_8U ? image.at<std::uint8_t>(yy, xx) : image.at<float>(yy, xx);
  };
  const double top = at(y0, x0) * (1 - fx) + at(y0, x1) * fx;
  const double bottom = at(y1, x0) * (1 - fx) + at(y1, x1) * fx;
  return static_cast<float>(top * (1 - fy) + bottom * fy);
}

PiecewiseAffineWarp::PiecewiseAffineWarp(Shape2D reference, std::vector<Triangle> triangles, cv::Size frame_size)
    : reference_(std::move(reference)), triangles_(std::move(triangles)), frame_size_(frame_size) {
  cv::Mat taken = cv::Mat::zeros(frame_size_, CV_8U);
  for (int t = 0; t < static_cast<int>(triangles_.size()); ++t) {
    const auto& tri = triangles_[t];
    for ([[maybe_unused]] int v : tri) FACETRACK_CHECK(v >= 0 && v < reference_.rows());
    const Eigen::Vector2d a = point(reference_, tri[0]), b = point(reference_, tri[1]), c = point(reference_, tri[2]);
    // The triangle's box in whole pixels, clipped to the frame before the conversion to int (a
    // corner far outside it, even past int's range, lands on its edge).
    const auto clip = [](double v, int size) {
      return static_cast<int>(std::clamp(v, -1.0, static_cast<double>(size)));
    };
    const int x0 = std::max(0, clip(std::floor(std::min({a.x(), b.x(), c.x()})), frame_size_.width));
    const int x1 = std::min(frame_size_.width - 1, clip(std::ceil(std::max({a.x(), b.x(), c.x()})), frame_size_.width));
    const int y0 = std::max(0, clip(std::floor(std::min({a.y(), b.y(), c.y()})), frame_size_.height));
    const int y1 =
        std::min(frame_size_.height - 1, clip(std::ceil(std::max({a.y(), b.y(), c.y()})), frame_size_.height));
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        if (taken.at<std::uint8_t>(y, x)) continue;
        std::array<double, 3> w{};
        if (!barycentric(Eigen::Vector2d(x, y), a, b, c, w) || !inside(w)) continue;
        taken.at<std::uint8_t>(y, x) = 1;
        pixels_.push_back({x, y, t, w});
      }
    }
  }
  // Row-major pixel order, so that a warped texture reads like an image.
  std::sort(pixels_.begin(), pixels_.end(),
            [](const Pixel& p, const Pixel& q) { return p.y != q.y ? p.y < q.y : p.x < q.x; });
}

cv::Mat PiecewiseAffineWarp::inside_mask() const {
  cv::Mat mask = cv::Mat::zeros(frame_size_, CV_8U);
  for (const auto& p : pixels_) mask.at<std::uint8_t>(p.y, p.x) = 255;
  return mask;
}

Eigen::Vector2d PiecewiseAffineWarp::image_point(const Pixel& pixel, const Shape2D& shape) const {
  const auto& tri = triangles_[pixel.triangle];
  return pixel.barycentric[0] * point(shape, tri[0]) + pixel.barycentric[1] * point(shape, tri[1]) +
         pixel.barycentric[2] * point(shape, tri[2]);
}

Eigen::VectorXf PiecewiseAffineWarp::sample(const cv::Mat& image, const Shape2D& shape,
                                            const std::vector<int>& pixel_indices) const {
  FACETRACK_CHECK(shape.rows() == reference_.rows());
  Eigen::VectorXf values(static_cast<Eigen::Index>(pixel_indices.size()));
  for (std::size_t i = 0; i < pixel_indices.size(); ++i) {
    const Eigen::Vector2d p = image_point(pixels_[pixel_indices[i]], shape);
    values(static_cast<Eigen::Index>(i)) = bilinear(image, p.x(), p.y());
  }
  return values;
}

cv::Mat PiecewiseAffineWarp::warp(const cv::Mat& image, const Shape2D& shape) const {
  FACETRACK_CHECK(shape.rows() == reference_.rows());
  cv::Mat frame = cv::Mat::zeros(frame_size_, CV_32F);
  for (const auto& px : pixels_) {
    const Eigen::Vector2d p = image_point(px, shape);
    frame.at<float>(px.y, px.x) = bilinear(image, p.x(), p.y());
  }
  return frame;
}

cv::Mat PiecewiseAffineWarp::warp_back(const cv::Mat& frame_image, const Shape2D& shape, cv::Size image_size,
                                       cv::Mat* coverage) const {
  FACETRACK_CHECK(frame_image.type() == CV_32F && frame_image.size() == frame_size_);
  cv::Mat out = cv::Mat::zeros(image_size, CV_32F);
  const cv::Mat valid = inside_mask();
  cv::Mat painted = cv::Mat::zeros(image_size, CV_8U);
  for (const auto& tri : triangles_) {
    const Eigen::Vector2d a = point(shape, tri[0]), b = point(shape, tri[1]), c = point(shape, tri[2]);
    const int x0 = std::max(0, static_cast<int>(std::floor(std::min({a.x(), b.x(), c.x()}))));
    const int x1 = std::min(image_size.width - 1, static_cast<int>(std::ceil(std::max({a.x(), b.x(), c.x()}))));
    const int y0 = std::max(0, static_cast<int>(std::floor(std::min({a.y(), b.y(), c.y()}))));
    const int y1 = std::min(image_size.height - 1, static_cast<int>(std::ceil(std::max({a.y(), b.y(), c.y()}))));
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        if (painted.at<std::uint8_t>(y, x)) continue;
        std::array<double, 3> w{};
        if (!barycentric(Eigen::Vector2d(x, y), a, b, c, w) || !inside(w)) continue;
        const Eigen::Vector2d r =
            w[0] * point(reference_, tri[0]) + w[1] * point(reference_, tri[1]) + w[2] * point(reference_, tri[2]);
        out.at<float>(y, x) = bilinear_within(frame_image, valid, r.x(), r.y());
        painted.at<std::uint8_t>(y, x) = 255;
      }
    }
  }
  if (coverage) *coverage = painted;
  return out;
}

}  // namespace facetrack
