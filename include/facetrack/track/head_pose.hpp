#pragma once
// Head pose from 2D landmarks: a rigid mean 3D head (the 68 iBUG points) fitted under weak
// perspective in closed form (initial_pose). The pose and its axes are those of
// facetrack/core/geometry3d.hpp, which the tracking CSV's pose columns use too.
//
// A face model carries its mean head (section HEAD, written by ft-train), so a tracker has a
// head pose without any other file.

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>

#include "facetrack/core/geometry.hpp"
#include "facetrack/core/geometry3d.hpp"
#include "facetrack/core/section_tag.hpp"

namespace facetrack {

class ModelFile;

class HeadPoseEstimator {
 public:
  HeadPoseEstimator() = default;
  // `mean_head`: the 68 iBUG landmarks of a mean 3D head in avatar axes (geometry3d.hpp), in any
  // unit. Throws Error unless it is 68 x 3 and finite.
  explicit HeadPoseEstimator(Points3D mean_head);
  // The mean head of a 3D landmark file (read_landmarks_3d, e.g. the ICT avatar's
  // ibug68_mean_neutral.txt). Throws Error naming the file (and line).
  static HeadPoseEstimator load_landmarks_3d(const std::filesystem::path& path);

  bool empty() const { return mean_head_.rows() == 0; }
  const Points3D& mean_head() const { return mean_head_; }

  // The pose of a 68-point image shape. The jaw (points 0-16) is left out: a tracker's jaw points
  // slide along the silhouette as the head turns, the 3D head's do not. Must not be empty.
  WeakPerspectivePose estimate(const Shape2D& shape) const;
  // Where the mean head's 68 points land under `pose` (for drawing, and for tests).
  Shape2D project(const WeakPerspectivePose& pose) const;

  // Section HEAD (docs/model-format.md). read() throws Error for a missing, newer or corrupt
  // section.
  static constexpr SectionTag kSectionTag = make_tag("HEAD");
  static constexpr std::uint32_t kSectionVersion = 1;
  void write(ModelFile& file) const;
  static HeadPoseEstimator read(const ModelFile& file);

 private:
  Points3D mean_head_;
};

}  // namespace facetrack
