#pragma once
// Shapes and models with known truth, for the models' tests.

#include <random>
#include <vector>

#include "facetrack/core/landmarks.hpp"
#include "facetrack/models/shape_model.hpp"
#include "facetrack/models/shape_model_training.hpp"

namespace facetrack::testing {

// A face-like 68-point shape: an ellipse of points, roughly in the iBUG layout, with the
// outer eye corners 40 px apart, centred at (cx, cy).
inline Shape2D synthetic_face(double cx = 100, double cy = 100) {
  Shape2D s(68, 2);
  // Jaw: from the image's left ear (0) round the chin (8) to the right (16).
  for (int i = 0; i < 17; ++i) s(i, 1) = cy + 10 + 40 * std::sin(3.14159265 * i / 16.0);
  for (int i = 0; i < 17; ++i) s(i, 0) = cx - 45 + 90.0 * i / 16.0;
  for (int i = 0; i < 5; ++i) s.row(17 + i) << cx - 35 + 6 * i, cy - 30 - (i == 2 ? 3 : 0);
  for (int i = 0; i < 5; ++i) s.row(22 + i) << cx + 11 + 6 * i, cy - 30 - (i == 2 ? 3 : 0);
  for (int i = 0; i < 4; ++i) s.row(27 + i) << cx, cy - 15 + 7 * i;
  for (int i = 0; i < 5; ++i) s.row(31 + i) << cx - 8 + 4 * i, cy + 12 + (i == 2 ? 2 : 0);
  const double eye[6][2] = {{-20, 0}, {-15, -4}, {-9, -4}, {-4, 0}, {-9, 3}, {-15, 3}};
  for (int i = 0; i < 6; ++i) s.row(36 + i) << cx + eye[i][0], cy - 18 + eye[i][1];
  for (int i = 0; i < 6; ++i) s.row(42 + (i < 4 ? 3 - i : 9 - i)) << cx - eye[i][0], cy - 18 + eye[i][1];
  for (int i = 0; i < 12; ++i) {
    const double t = 2 * 3.14159265 * i / 12.0;
    s.row(48 + i) << cx - 16 * std::cos(t), cy + 28 - 8 * std::sin(t);
  }
  for (int i = 0; i < 8; ++i) {
    const double t = 2 * 3.14159265 * i / 8.0;
    s.row(60 + i) << cx - 11 * std::cos(t), cy + 28 - 3 * std::sin(t);
  }
  return s;
}

// n random shapes: the synthetic face deformed by a few smooth random modes and placed with a
// random similarity.
inline std::vector<Shape2D> synthetic_training_shapes(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  const Shape2D base = synthetic_face(0, 0);
  std::vector<Shape2D> shapes;
  for (int k = 0; k < n; ++k) {
    Shape2D s = base;
    const double open = 4 * gauss(rng), wide = 0.05 * gauss(rng), brow = 2 * gauss(rng);
    for (int i = 48; i < 68; ++i) s(i, 1) += (s(i, 1) > 28 ? open : -open) * 0.5;
    s.col(0) *= 1.0 + wide;
    for (int i = 17; i < 27; ++i) s(i, 1) -= brow;
    s += 0.3 * Shape2D::NullaryExpr(68, 2, [&]() { return gauss(rng); });
    const auto pose = SimilarityTransform::from_scale_rotation(1.0 + 0.5 * uniform(rng), 0.3 * uniform(rng),
                                                               200 + 50 * uniform(rng), 150 + 50 * uniform(rng));
    shapes.push_back(pose.apply(s));
  }
  return shapes;
}

// The shape model of synthetic_training_shapes(n, seed), at the 97% of the variance the tests
// were written for: the shapes' modes of mouth, width, brows and size, and the largest of their
// noise's. The library's default (99%) is chosen for real faces, and here it would keep dozens of
// modes of the noise alone.
inline ShapeModel synthetic_shape_model(int n, unsigned seed) {
  ShapeModelTrainingOptions options;
  options.variance_fraction = 0.97;
  return train_shape_model(synthetic_training_shapes(n, seed), options);
}

}  // namespace facetrack::testing
