#include "facetrack/retarget/landmark_weights.hpp"

#include "facetrack/core/error.hpp"

namespace facetrack {

Eigen::VectorXd RegionWeights::per_landmark() const {
  Eigen::VectorXd w = Eigen::VectorXd::Ones(68);
  w.head(17).setConstant(jaw);           // 0-16
  w.segment(17, 10).setConstant(brows);  // 17-26
  w.segment(48, 20).setConstant(lips);   // 48-67
  return w;
}

void RegionWeights::validate() const {
  if (!(jaw >= 0 && jaw <= 1)) throw Error("landmark weights: the jaw's must be in [0, 1]");
  if (!(brows >= 0 && brows <= 1)) throw Error("landmark weights: the brows' must be in [0, 1]");
  if (!(lips >= 0 && lips <= 1)) throw Error("landmark weights: the lips' must be in [0, 1]");
}

}  // namespace facetrack
