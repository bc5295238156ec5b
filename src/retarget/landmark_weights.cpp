#include "facetrack/retarget/landmark_weights.hpp"

#include <sstream>

#include "facetrack/core/error.hpp"

namespace facetrack {

namespace {

void check_weight(const char* region, double weight) {
  if (weight >= 0 && weight <= 1) return;
  std::ostringstream message;
  message << "landmark weights: the " << region << " weight must be in [0, 1], not " << weight;
  throw Error(message.str());
}

}  // namespace

Eigen::VectorXd RegionWeights::per_landmark() const {
  Eigen::VectorXd w = Eigen::VectorXd::Ones(68);
  w.head(17).setConstant(jaw);           // 0-16
  w.segment(17, 10).setConstant(brows);  // 17-26
  w.segment(48, 20).setConstant(lips);   // 48-67
  return w;
}

void RegionWeights::validate() const {
  check_weight("jaw", jaw);
  check_weight("brow", brows);
  check_weight("lip", lips);
}

}  // namespace facetrack
