#include "facetrack/track/head_pose.hpp"

#include <Eigen/SVD>

#include "facetrack/core/byte_io.hpp"
#include "facetrack/core/check.hpp"
#include "facetrack/core/error.hpp"
#include "facetrack/core/landmarks.hpp"
#include "facetrack/core/model_file.hpp"

namespace facetrack {

namespace {

constexpr int kFirstPosePoint = 17;  // the jaw 0-16 is not used

// Why `points` cannot be a mean head, or empty: 68 x 3, finite, and not flat (the closed-form
// pose needs points that are not all in a plane).
std::string mean_head_problem(const Points3D& points) {
  if (points.rows() != ibug68::kNumPoints) return std::to_string(points.rows()) + " points (68 expected)";
  if (!points.allFinite()) return "non-finite coordinates";
  const Points3D used = points.bottomRows(ibug68::kNumPoints - kFirstPosePoint);
  const Eigen::MatrixXd centred = used.rowwise() - used.colwise().mean();
  const Eigen::Vector3d spread = Eigen::JacobiSVD<Eigen::MatrixXd>(centred).singularValues();
  if (!(spread(2) > 1e-6 * spread(0))) return "the points are all in a plane";
  return {};
}

}  // namespace

HeadPoseEstimator::HeadPoseEstimator(Points3D mean_head) : mean_head_(std::move(mean_head)) {
  if (const std::string problem = mean_head_problem(mean_head_); !problem.empty())
    throw Error("mean 3D head: " + problem);
}

HeadPoseEstimator HeadPoseEstimator::load_landmarks_3d(const std::filesystem::path& path) {
  const Points3D points = read_landmarks_3d(path);
  if (const std::string problem = mean_head_problem(points); !problem.empty())
    throw Error(path.string() + ": not a mean 3D head (" + problem + ")");
  return HeadPoseEstimator(points);
}

WeakPerspectivePose HeadPoseEstimator::estimate(const Shape2D& shape) const {
  FACETRACK_CHECK(!empty() && shape.rows() == mean_head_.rows());
  const Eigen::Index n = mean_head_.rows() - kFirstPosePoint;
  return initial_pose(mean_head_.bottomRows(n), shape.bottomRows(n));
}

Shape2D HeadPoseEstimator::project(const WeakPerspectivePose& pose) const {
  return pose.project(mean_head_);
}

void HeadPoseEstimator::write(ModelFile& file) const {
  FACETRACK_CHECK(!empty());
  ByteWriter w;
  w.matrix_f64(mean_head_);
  file.add(kSectionTag, kSectionVersion, w);
}

HeadPoseEstimator HeadPoseEstimator::read(const ModelFile& file) {
  ByteReader r = file.reader(kSectionTag, kSectionVersion);
  const Eigen::MatrixXd points = r.matrix_f64();
  r.expect_end();
  if (points.cols() != 3) r.fail("corrupt (the mean head's points are not 3D)");
  const Points3D mean_head = points;
  if (const std::string problem = mean_head_problem(mean_head); !problem.empty())
    r.fail("corrupt (mean 3D head: " + problem + ")");
  return HeadPoseEstimator(mean_head);
}

}  // namespace facetrack
