#include "facetrack/track/head_pose.hpp"

#include <Eigen/Dense>
#include <Eigen/SVD>
#include <cmath>
#include <fstream>
#include <sstream>

#include "facetrack/core/error.hpp"
#include "facetrack/core/input_file.hpp"
#include "facetrack/core/landmarks.hpp"

namespace facetrack {

namespace {
constexpr int kFirstPosePoint = 17;  // the jaw 0-16 is not used
}

HeadPoseEstimator::HeadPoseEstimator(Points3D68 face) : face_(std::move(face)) {}

HeadPoseEstimator HeadPoseEstimator::load_ict_landmarks(const std::filesystem::path& path) {
  require_regular_file(path, "3D landmark file");
  std::ifstream in(path);
  if (!in) throw Error(path.string() + ": cannot open the 3D landmark file");
  Points3D68 face(ibug68::kNumPoints, 3);
  int count = 0, line_number = 0;
  std::string line;
  while (std::getline(in, line)) {
    ++line_number;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    std::istringstream fields(line);
    double id = 0, x = 0, y = 0, z = 0;
    if (!(fields >> id >> x >> y >> z))
      throw Error(path.string() + ":" + std::to_string(line_number) + ": expected 'vertex_id x y z'");
    if (count >= ibug68::kNumPoints) throw Error(path.string() + ": more than 68 points");
    face.row(count++) << x, -y, -z;  // ICT: y up, z towards the camera
  }
  if (count != ibug68::kNumPoints) throw Error(path.string() + ": expected 68 points, found " + std::to_string(count));
  return HeadPoseEstimator(face);
}

Eigen::Matrix3d HeadPoseEstimator::rotation_matrix(const Eigen::Vector3d& r) {
  return (Eigen::AngleAxisd(r.x(), Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(r.y(), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(r.z(), Eigen::Vector3d::UnitZ()))
      .toRotationMatrix();
}

HeadPose HeadPoseEstimator::estimate(const Shape2D& shape) const {
  HeadPose pose;
  if (empty() || shape.rows() != face_.rows()) return pose;
  const int n = static_cast<int>(face_.rows()) - kFirstPosePoint;
  const Eigen::MatrixXd X = face_.bottomRows(n);
  const Eigen::MatrixXd x = shape.bottomRows(n);
  const Eigen::RowVector3d Xc = X.colwise().mean();
  const Eigen::RowVector2d xc = x.colwise().mean();
  const Eigen::MatrixXd Xz = X.rowwise() - Xc;
  const Eigen::MatrixXd xz = x.rowwise() - xc;
  // The best affine camera (2 x 3), then the nearest scaled rotation: A = U S V^T -> s U V^T.
  const Eigen::Matrix<double, 3, 2> At = (Xz.transpose() * Xz).ldlt().solve(Xz.transpose() * xz);
  const Eigen::Matrix<double, 2, 3> A = At.transpose();
  Eigen::JacobiSVD<Eigen::Matrix<double, 2, 3>> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix<double, 2, 3> rows = svd.matrixU() * svd.matrixV().leftCols<2>().transpose();
  pose.scale = svd.singularValues().mean();
  Eigen::Matrix3d R;
  R.row(0) = rows.row(0);
  R.row(1) = rows.row(1);
  R.row(2) = R.row(0).cross(R.row(1));
  // R = Rx(a) Ry(b) Rz(c): R(0,2) = sin b, R(1,2) = -sin a cos b, R(2,2) = cos a cos b,
  // R(0,1) = -cos b sin c, R(0,0) = cos b cos c.
  pose.rotation.y() = std::asin(std::clamp(R(0, 2), -1.0, 1.0));
  pose.rotation.x() = std::atan2(-R(1, 2), R(2, 2));
  pose.rotation.z() = std::atan2(-R(0, 1), R(0, 0));
  const Eigen::Matrix<double, 2, 3> P = pose.scale * rotation_matrix(pose.rotation).topRows<2>();
  pose.translation = xc.transpose() - P * Xc.transpose();
  const Eigen::MatrixXd projected = (X * P.transpose()).rowwise() + pose.translation.transpose();
  pose.residual = std::sqrt((projected - x).squaredNorm() / n) / std::max(ibug68::inter_ocular_distance(shape), 1e-9);
  return pose;
}

Shape2D HeadPoseEstimator::project(const HeadPose& pose) const {
  const Eigen::Matrix<double, 2, 3> P = pose.scale * rotation_matrix(pose.rotation).topRows<2>();
  Shape2D out = (face_ * P.transpose()).rowwise() + pose.translation.transpose();
  return out;
}

}  // namespace facetrack
