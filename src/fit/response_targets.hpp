#pragma once
// What the fitter pulls each landmark towards, from its response map (private to
// facetrack_fit, exposed here for the tests).

#include <Eigen/Core>

#include "facetrack/patches/patch_experts.hpp"

namespace facetrack::detail {

// The paper's eq. 5: the map's peak u (refined to sub-pixel by a parabola through its
// neighbours when `subpixel`), and the probability-weighted covariance about it.
struct GaussianTarget {
  Eigen::Vector2d mean;
  Eigen::Matrix2d covariance;
};
GaussianTarget gaussian_target(const ResponseMap& map, bool subpixel);

// One regularised landmark mean-shift target: the kernel-weighted mean of the map's positions
// around the current estimate `x` (Gaussian kernel of standard deviation sigma).
Eigen::Vector2d mean_shift_target(const ResponseMap& map, const Eigen::Vector2d& x, double sigma);

// The map's probability at the grid position nearest `x` (0 outside the window).
double probability_at(const ResponseMap& map, const Eigen::Vector2d& x);

}  // namespace facetrack::detail
