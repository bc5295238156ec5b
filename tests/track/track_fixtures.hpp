#pragma once
// Fixtures of the track tests: a mean 3D head that fits synthetic faces, and its ICT file.

#include <filesystem>
#include <fstream>

#include "facetrack/core/geometry3d.hpp"

namespace facetrack::testing {

// A mean 3D head (avatar axes: +y up, +z towards the camera) whose frontal view is the 68-point
// `frontal` shape (image axes): a dome, deepest at the face's middle, with the nose standing out.
inline Points3D mean_head_from(const Shape2D& frontal) {
  const Eigen::RowVector2d centre = frontal.colwise().mean();
  const double radius = 2.0 * std::sqrt((frontal.rowwise() - centre).squaredNorm() / frontal.rows());
  Points3D head(frontal.rows(), 3);
  for (Eigen::Index i = 0; i < frontal.rows(); ++i) {
    const double x = frontal(i, 0) - centre.x(), y = centre.y() - frontal(i, 1);
    const bool nose = i >= 27 && i <= 35;
    head.row(i) << x, y, radius - (x * x + y * y) / (2 * radius) + (nose ? 0.15 * radius : 0.0);
  }
  return head;
}

// `head` as an ICT 3D landmark file ("vertex_id x y z").
inline void write_landmarks_3d(const std::filesystem::path& path, const Points3D& head) {
  std::ofstream out(path);
  out.precision(17);
  for (Eigen::Index i = 0; i < head.rows(); ++i)
    out << i << " " << head(i, 0) << " " << head(i, 1) << " " << head(i, 2) << "\n";
}

}  // namespace facetrack::testing
