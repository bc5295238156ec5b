#pragma once
// How much each region of the 68 landmarks counts in a fit of the 3D landmarks to the tracked
// ones: the weights of the squared residuals by region, the nose and the eyes 1. The jaw points
// slide along the silhouette in images but are fixed vertices of the model, and the tracker
// places the brows and the lips less well than the eyes, so those count less. The neutral fit
// (LandmarkFitOptions) and the per-frame solve (RetargetOptions) each hold their own.

#include <Eigen/Core>

namespace facetrack {

struct RegionWeights {
  double jaw = 1.0;    // points 0-16
  double brows = 1.0;  // 17-26
  double lips = 1.0;   // 48-67

  // The 68 per-landmark weights.
  Eigen::VectorXd per_landmark() const;
  void validate() const;  // throws Error: each in [0, 1]
};

}  // namespace facetrack
