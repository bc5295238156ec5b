#pragma once
// Training the response maps' regressor (facetrack/fit/response_map_regressor.hpp): ridge
// regression from the features at fits of the training faces to the offsets that bring each
// fit's landmarks to the truth. The caller makes the fits, as the regressor will be used after
// them (ft-train: the still-image pipeline's own fit of every training face and of its mirror,
// FaceModelTrainer), and gives each fit's features and offsets (response_map_training_row).

#include <Eigen/Core>

#include "facetrack/fit/response_map_regressor.hpp"

namespace facetrack {

struct ResponseMapRegressorTrainingOptions {
  // The patch scale whose maps are read: -1 the experts' finest (the still-image fit's last
  // level). The coarser 35-px scale with it, or a window of 5 or 9, measured the same
  // (docs/results.md).
  int scale = -1;
  // Each map's side (odd, frame pixels).
  int window = 7;
  // Ridge strength, relative to the mean diagonal entry of the centred features' X'X: on the
  // dev split 3.160 / 3.153 / 3.166% mean NME at 3.6 / 10.7 / 36 with the fit split's 3,554
  // training fits (3.20% without; docs/results.md).
  double ridge = 10.0;
  // Training fits with a mean landmark error beyond this fraction of the inter-ocular distance
  // (ResponseMapTrainingRow::fit_error) are left out: a fit of the wrong face (a box on a
  // shoulder) teaches nothing about the maps, and its squared error outweighs hundreds of others
  // in the least squares.
  double max_fit_error = 0.08;

  void validate() const;  // throws Error
};

// One training fit's row: its features and the offsets (frame pixels) from the fit to `truth`
// (iBUG-68 landmarks: the error is measured by their inter-ocular distance).
struct ResponseMapTrainingRow {
  ResponseMapFeatures features;
  Eigen::VectorXf offsets;
  // Mean landmark error of the fit, as a fraction of the truth's inter-ocular distance.
  double fit_error = 0.0;
};
ResponseMapTrainingRow response_map_training_row(const cv::Mat& gray, const Shape2D& fit, const Shape2D& truth,
                                                 const PatchExperts& experts, const ShapeModel& shape_model,
                                                 int scale, int window);

struct ResponseMapRegressorSummary {
  int training_fits = 0;  // rows used (0: no regressor trained)
  int left_out = 0;       // rows beyond max_fit_error
  double nme_before = 0;  // the rows used: mean landmark error of the fits, fraction of the inter-ocular distance
  double nme_after = 0;   // ... and corrected by the regressor (on its own training fits)
};

// The regressor learned from `rows` (their features read at options.scale resolved and
// options.window). Throws Error when no row is within max_fit_error or the rows disagree in size.
ResponseMapRegressor train_response_map_regressor(const std::vector<ResponseMapTrainingRow>& rows, int scale,
                                                  const ResponseMapRegressorTrainingOptions& options,
                                                  ResponseMapRegressorSummary* summary = nullptr);

}  // namespace facetrack
