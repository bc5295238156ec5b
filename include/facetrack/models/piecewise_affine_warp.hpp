#pragma once
// Piecewise-affine warp between a fixed reference shape (the "frame", e.g. the mean shape at a
// chosen resolution) and any shape with the same points, over a fixed triangulation.
//
// Every frame pixel inside the triangulated hull is precomputed once with its triangle and
// barycentric coordinates, so a warp is one weighted sum and one bilinear lookup per pixel.
// Those coordinates are also the warp's derivative with respect to the shape's vertices, which
// the AAM texture term of the fitter needs.

#include <array>
#include <opencv2/core.hpp>
#include <vector>

#include "facetrack/core/geometry.hpp"

namespace facetrack {

class PiecewiseAffineWarp {
 public:
  struct Pixel {
    int x = 0;  // in the frame
    int y = 0;
    int triangle = 0;
    std::array<double, 3> barycentric{};  // weights of the triangle's three vertices
  };

  PiecewiseAffineWarp() = default;
  // reference: the frame's shape in frame pixel coordinates; frame_size must contain it.
  PiecewiseAffineWarp(Shape2D reference, std::vector<Triangle> triangles, cv::Size frame_size);

  const Shape2D& reference() const { return reference_; }
  const std::vector<Triangle>& triangles() const { return triangles_; }
  cv::Size frame_size() const { return frame_size_; }
  const std::vector<Pixel>& pixels() const { return pixels_; }
  // 255 on frame pixels inside the hull.
  cv::Mat inside_mask() const;

  // Where frame pixel `pixel` lands in an image in which the face has `shape`.
  Eigen::Vector2d image_point(const Pixel& pixel, const Shape2D& shape) const;

  // Samples `image` (8-bit or float, one channel) at the pixels with the given indices into
  // pixels(), bilinearly; points outside the image read the nearest border pixel.
  Eigen::VectorXf sample(const cv::Mat& image, const Shape2D& shape, const std::vector<int>& pixel_indices) const;
  // The whole frame: a CV_32F image of frame_size(), 0 outside the hull.
  cv::Mat warp(const cv::Mat& image, const Shape2D& shape) const;
  // The inverse: paints a CV_32F frame image back into an image of `image_size` in which the
  // face has `shape`; pixels outside the shape's hull are 0 and `coverage` (optional) marks the
  // painted ones with 255.
  cv::Mat warp_back(const cv::Mat& frame_image, const Shape2D& shape, cv::Size image_size,
                    cv::Mat* coverage = nullptr) const;

 private:
  Shape2D reference_;
  std::vector<Triangle> triangles_;
  cv::Size frame_size_;
  std::vector<Pixel> pixels_;
};

// Bilinear interpolation at (x, y) of a one-channel 8-bit or float image, clamped at the border.
float bilinear(const cv::Mat& image, double x, double y);

}  // namespace facetrack
