#include "facetrack/retarget/avatar_render.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include "facetrack/core/error.hpp"

namespace facetrack {

void RenderOptions::validate() const {
  if (size.width < 1 || size.height < 1 || size.width > 16384 || size.height > 16384)
    throw Error("render: image size must be between 1 and 16384 pixels");
  if (!(light.norm() > 0)) throw Error("render: the light direction must be non-zero");
  if (!(ambient >= 0 && ambient <= 1)) throw Error("render: ambient must be in [0, 1]");
}

WeakPerspectivePose framing_pose(const Points3D& vertices, cv::Size size, const Eigen::Vector3d& rotation,
                                 double fill) {
  WeakPerspectivePose pose;
  pose.rotation = rotation;
  const Eigen::RowVector3d lo = vertices.colwise().minCoeff(), hi = vertices.colwise().maxCoeff();
  const double extent = std::max({hi.x() - lo.x(), hi.y() - lo.y(), 1e-12});
  pose.scale = fill * std::min(size.width, size.height) / extent;
  // Centre the rotated box centre.
  const Eigen::Vector3d centre = 0.5 * (lo + hi).transpose();
  const Eigen::Vector2d projected = pose.scale * (pose.model_rotation() * centre).head<2>();
  pose.translation = Eigen::Vector2d(0.5 * (size.width - 1), 0.5 * (size.height - 1)) - projected;
  return pose;
}

cv::Mat render_mesh(const Points3D& vertices, const std::vector<MeshTriangle>& triangles,
                    const WeakPerspectivePose& pose, const RenderOptions& options) {
  options.validate();
  const Eigen::Index n = vertices.rows();
  for (const auto& t : triangles)
    for (int i : t)
      if (i < 0 || i >= n)
        throw Error("render: a triangle uses vertex " + std::to_string(i) + " of " + std::to_string(n));

  // Vertices in camera axes, and area-weighted vertex normals (model axes, then rotated).
  const Eigen::Matrix3d rotation = pose.model_rotation();
  Eigen::MatrixXd camera(n, 3);
  Points3D normals = Points3D::Zero(n, 3);
#pragma omp parallel for schedule(static)
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector3d p = rotation * vertices.row(i).transpose();
    camera.row(i) << pose.scale * p.x() + pose.translation.x(), pose.scale * p.y() + pose.translation.y(), p.z();
  }
  for (const auto& t : triangles) {
    const Eigen::RowVector3d e1 = vertices.row(t[1]) - vertices.row(t[0]);
    const Eigen::RowVector3d e2 = vertices.row(t[2]) - vertices.row(t[0]);
    const Eigen::RowVector3d face = e1.cross(e2);  // |face| = twice the area: area weighting
    for (int i : t) normals.row(i) += face;
  }
  const Eigen::Vector3d light = options.light.normalized();
  Eigen::VectorXd intensity(n);
#pragma omp parallel for schedule(static)
  for (Eigen::Index i = 0; i < n; ++i) {
    const double length = normals.row(i).norm();
    const Eigen::Vector3d normal =
        length > 0 ? Eigen::Vector3d(rotation * normals.row(i).transpose() / length) : Eigen::Vector3d(0, 0, -1);
    intensity(i) = options.ambient + (1.0 - options.ambient) * std::abs(normal.dot(light));
  }

  const int width = options.size.width, height = options.size.height;
  cv::Mat image(options.size, CV_8UC3, cv::Scalar(options.background[0], options.background[1], options.background[2]));
  std::vector<double> depth(static_cast<std::size_t>(width) * static_cast<std::size_t>(height),
                            std::numeric_limits<double>::infinity());
  // Pixel centres are at integer coordinates (the 0-based convention of the landmarks).
  for (const auto& t : triangles) {
    const Eigen::Vector3d a = camera.row(t[0]).transpose(), b = camera.row(t[1]).transpose(),
                          c = camera.row(t[2]).transpose();
    const double area = (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
    if (std::abs(area) < 1e-12) continue;
    const int x0 = std::max(0, static_cast<int>(std::ceil(std::min({a.x(), b.x(), c.x()}))));
    const int x1 = std::min(width - 1, static_cast<int>(std::floor(std::max({a.x(), b.x(), c.x()}))));
    const int y0 = std::max(0, static_cast<int>(std::ceil(std::min({a.y(), b.y(), c.y()}))));
    const int y1 = std::min(height - 1, static_cast<int>(std::floor(std::max({a.y(), b.y(), c.y()}))));
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        // Barycentric coordinates by edge functions; the sign of `area` fixes the orientation.
        const double w0 = ((b.x() - x) * (c.y() - y) - (b.y() - y) * (c.x() - x)) / area;
        const double w1 = ((c.x() - x) * (a.y() - y) - (c.y() - y) * (a.x() - x)) / area;
        const double w2 = 1.0 - w0 - w1;
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        const double z = w0 * a.z() + w1 * b.z() + w2 * c.z();
        double& stored =
            depth[static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)];
        if (z >= stored) continue;
        stored = z;
        const double shade = w0 * intensity(t[0]) + w1 * intensity(t[1]) + w2 * intensity(t[2]);
        cv::Vec3b& pixel = image.at<cv::Vec3b>(y, x);
        for (int k = 0; k < 3; ++k)
          pixel[k] = static_cast<unsigned char>(std::clamp(shade * options.colour[k], 0.0, 255.0));
      }
    }
  }
  return image;
}

}  // namespace facetrack
