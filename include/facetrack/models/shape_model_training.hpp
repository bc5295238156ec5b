#pragma once
// Training the point distribution model: generalised Procrustes alignment, then PCA.

#include <vector>

#include "facetrack/core/landmarks.hpp"
#include "facetrack/models/shape_model.hpp"

namespace facetrack {

struct ShapeModelTrainingOptions {
  // Keep the fewest modes whose eigenvalues add up to this fraction of the total variance.
  // 0.99 (45 modes for the 300-W photos and their mirrors) fits unseen faces better than 0.97
  // (25 modes) or 0.98, and as well as 0.995 or 0.999 (docs/results.md, "The shape model's
  // modes").
  double variance_fraction = 0.99;
  // Upper limit on the number of modes (0: no limit).
  int max_modes = 0;
  // Add the left-right mirror of every shape (iBUG-68 only), which doubles the data and makes
  // the model symmetric.
  Mirroring mirroring;
  // Generalised Procrustes: iterations at most, and the change of the mean that stops it.
  int procrustes_iterations = 30;
  double procrustes_tolerance = 1e-9;

  void validate() const;  // throws Error
};

// Generalised Procrustes alignment: every shape centred, scaled and rotated onto a common mean
// (itself centred, with unit RMS radius). Returns the aligned shapes; `mean` receives the mean.
std::vector<Shape2D> procrustes_align(const std::vector<Shape2D>& shapes, Shape2D& mean, int iterations = 30,
                                      double tolerance = 1e-9);

// Throws Error for fewer than two shapes or shapes of different sizes.
ShapeModel train_shape_model(const std::vector<Shape2D>& shapes, const ShapeModelTrainingOptions& options = {});

}  // namespace facetrack
