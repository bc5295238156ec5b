#pragma once
// The picture of cumulative error distributions (CED): for each CSV, the fraction of images
// whose NME is at most x, for x from 0 to the failure threshold (a line plot, line_plot.hpp).

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "facetrack/core/evaluation.hpp"

namespace facetrack::eval {

struct PlotCurve {
  std::string label;  // shown in the legend with the AUC
  std::vector<CurvePoint> points;
  double auc = 0.0;
};

// A BGR image with axes, ticks, grid, one colour per curve and a legend.
cv::Mat draw_ced_plot(const std::vector<PlotCurve>& curves, double max_error);

}  // namespace facetrack::eval
