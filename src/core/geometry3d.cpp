#include "facetrack/core/geometry3d.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <string>
#include <string_view>
#include <vector>

#include "facetrack/core/check.hpp"
#include "facetrack/core/error.hpp"
#include "facetrack/core/file_error.hpp"
#include "facetrack/core/input_file.hpp"
#include "facetrack/core/landmarks.hpp"

namespace facetrack {

namespace {

// F: avatar axes to camera axes (its own inverse).
Eigen::Matrix3d avatar_to_camera() {
  return Eigen::Vector3d(1, -1, -1).asDiagonal();
}

// The numbers of one line of a 3D landmark file (after any '#'); throws naming path:line.
std::vector<double> parse_numbers(std::string_view text, const std::filesystem::path& path, std::size_t line) {
  std::vector<double> values;
  std::size_t pos = 0;
  while (pos < text.size()) {
    while (pos < text.size() && (text[pos] == ' ' || text[pos] == '\t' || text[pos] == '\r')) ++pos;
    const std::size_t start = pos;
    while (pos < text.size() && text[pos] != ' ' && text[pos] != '\t' && text[pos] != '\r') ++pos;
    if (start == pos) break;
    const std::string_view token = text.substr(start, pos - start);
    // from_chars does not take a leading '+', and is independent of the C locale.
    const char* begin = token.data() + (token.front() == '+' ? 1 : 0);
    double value = 0;
    const auto [end, ec] = std::from_chars(begin, token.data() + token.size(), value);
    if (ec != std::errc() || end != token.data() + token.size() || !std::isfinite(value))
      throw_file_error(path, line, "'" + std::string(token) + "' is not a number");
    values.push_back(value);
  }
  return values;
}

}  // namespace

Eigen::Matrix3d euler_to_matrix(const Eigen::Vector3d& e) {
  const Eigen::Matrix3d rx = Eigen::AngleAxisd(e.x(), Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Matrix3d ry = Eigen::AngleAxisd(e.y(), Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Matrix3d rz = Eigen::AngleAxisd(e.z(), Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return rx * ry * rz;
}

Eigen::Vector3d matrix_to_euler(const Eigen::Matrix3d& r) {
  // R = Rx Ry Rz has R(0,2) = sin(ry), R(1,2) = -sin(rx) cos(ry), R(2,2) = cos(rx) cos(ry),
  // R(0,1) = -cos(ry) sin(rz), R(0,0) = cos(ry) cos(rz).
  const double ry = std::asin(std::clamp(r(0, 2), -1.0, 1.0));
  return {std::atan2(-r(1, 2), r(2, 2)), ry, std::atan2(-r(0, 1), r(0, 0))};
}

double rotation_distance(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return Eigen::AngleAxisd(euler_to_matrix(a).transpose() * euler_to_matrix(b)).angle();
}

Eigen::Matrix3d WeakPerspectivePose::model_rotation() const {
  return euler_to_matrix(rotation) * avatar_to_camera();
}

Shape2D WeakPerspectivePose::project(const Points3D& points) const {
  const Eigen::Matrix<double, 2, 3> rows = model_rotation().topRows<2>();
  Shape2D out(points.rows(), 2);
  for (Eigen::Index i = 0; i < points.rows(); ++i)
    out.row(i) = (scale * (rows * points.row(i).transpose()) + translation).transpose();
  return out;
}

Eigen::VectorXd WeakPerspectivePose::depth(const Points3D& points) const {
  return points * model_rotation().row(2).transpose();
}

WeakPerspectivePose initial_pose(const Points3D& points, const Shape2D& image, const Eigen::VectorXd& weights) {
  FACETRACK_CHECK(points.rows() == image.rows() && points.rows() >= 4);
  const Eigen::Index n = points.rows();
  const Eigen::VectorXd w = weights.size() == n ? weights : Eigen::VectorXd::Ones(n);
  const double total = w.sum();
  const Eigen::RowVector3d mean3 = (w.transpose() * points) / total;
  const Eigen::RowVector2d mean2 = (w.transpose() * image) / total;
  const Eigen::MatrixXd x = points.rowwise() - mean3;
  const Eigen::MatrixXd s = image.rowwise() - mean2;
  // Weighted least squares s = x A^T: A^T = (x^T W x)^-1 x^T W s.
  const Eigen::Matrix3d xtx = x.transpose() * w.asDiagonal() * x;
  const Eigen::Matrix<double, 3, 2> at = xtx.ldlt().solve(x.transpose() * w.asDiagonal() * s);
  const Eigen::Matrix<double, 2, 3> a = at.transpose();
  // Nearest scaled orthonormal rows: A = U S V^T -> sigma = mean(S), rows = U V^T.
  // (Dynamic sizes: GCC 12 warns about Eigen's fixed-size 2 x 3 SVD internals.)
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(Eigen::MatrixXd(a), Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::Matrix<double, 2, 3> rows = svd.matrixU() * svd.matrixV().transpose();
  Eigen::Matrix3d rf;
  rf.row(0) = rows.row(0);
  rf.row(1) = rows.row(1);
  rf.row(2) = rows.row(0).cross(rows.row(1));
  WeakPerspectivePose pose;
  pose.scale = svd.singularValues().mean();
  // rf = R F, so R = rf F (F is its own inverse).
  pose.rotation = matrix_to_euler(rf * avatar_to_camera());
  const Eigen::Vector2d projected_mean = pose.scale * rows * mean3.transpose();
  pose.translation = mean2.transpose() - projected_mean;
  return pose;
}

Points3D read_landmarks_3d(const std::filesystem::path& path) {
  TextLines lines(path, "3D landmark file");
  std::vector<double> coordinates;
  std::string line;
  while (lines.next(line)) {
    const std::size_t number = lines.line_number();
    const std::string_view text = std::string_view(line).substr(0, line.find('#'));
    const std::vector<double> values = parse_numbers(text, path, number);
    if (values.empty()) continue;
    if (values.size() != 3 && values.size() != 4) throw_file_error(path, number, "expected 'vertex_id x y z'");
    if (coordinates.size() == 3 * ibug68::kNumPoints)
      throw_file_error(path, number, "more than " + std::to_string(ibug68::kNumPoints) + " points");
    coordinates.insert(coordinates.end(), values.end() - 3, values.end());
  }
  if (coordinates.size() != 3 * ibug68::kNumPoints)
    throw_file_error(
        path, 0,
        std::to_string(coordinates.size() / 3) + " points (" + std::to_string(ibug68::kNumPoints) + " expected)");
  return Eigen::Map<const Points3D>(coordinates.data(), ibug68::kNumPoints, 3);
}

}  // namespace facetrack
