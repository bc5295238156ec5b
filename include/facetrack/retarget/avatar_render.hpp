#pragma once
// A small software rasteriser for the avatar (no GPU, no window: it runs headless in CI):
// z-buffered triangles, Lambert shading with one directional light, Gouraud-interpolated.

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "facetrack/retarget/avatar.hpp"
#include "facetrack/core/geometry3d.hpp"

namespace facetrack {

struct RenderOptions {
  cv::Size size{360, 288};
  // Direction towards the light in camera axes (x right, y down, z away from the camera):
  // the default lights the face from the upper left, in front.
  Eigen::Vector3d light{-0.4, -0.5, -1.0};
  double ambient = 0.2;              // intensity of unlit surfaces, in [0, 1]
  cv::Vec3b colour{170, 190, 225};   // BGR albedo (a skin tone)
  cv::Vec3b background{40, 40, 40};  // BGR

  void validate() const;  // throws Error
};

// Renders the triangles of `vertices` (model axes, e.g. Avatar::evaluate()) placed in the image
// by `pose` into an 8-bit BGR image of options.size. Triangles facing away from the camera are
// drawn too (shaded by their absolute normal), so an open mesh shows its inside.
cv::Mat render_mesh(const Points3D& vertices, const std::vector<MeshTriangle>& triangles,
                    const WeakPerspectivePose& pose, const RenderOptions& options = {});

// A pose with the given rotation that centres `vertices` in an image of `size`, their extent
// (of the unrotated mesh's x-y bounding box) filling `fill` of the image.
WeakPerspectivePose framing_pose(const Points3D& vertices, cv::Size size, const Eigen::Vector3d& rotation = {0, 0, 0},
                                 double fill = 0.9);

}  // namespace facetrack
