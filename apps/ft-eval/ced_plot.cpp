#include "ced_plot.hpp"

#include <cstdio>

#include "line_plot.hpp"

namespace facetrack::eval {

namespace {

// A round tick spacing (in %) giving at most ten intervals.
double tick_step_percent(double max_percent) {
  for (double step : {0.5, 1.0, 2.0, 2.5, 5.0, 10.0, 20.0, 25.0, 50.0})
    if (max_percent / step <= 10.0 + 1e-9) return step;
  return 100.0;
}

}  // namespace

cv::Mat draw_ced_plot(const std::vector<PlotCurve>& curves, double max_error) {
  std::vector<apps::PlotSeries> series;
  for (const auto& curve : curves) {
    char auc[32];
    std::snprintf(auc, sizeof auc, "  (AUC %.3f)", curve.auc);
    apps::PlotSeries s{curve.label + auc, {}, false};
    for (const auto& point : curve.points) s.points.emplace_back(100.0 * point.error, point.fraction);
    series.push_back(std::move(s));
  }
  apps::PlotLayout layout;
  layout.title = "Cumulative error distribution";
  const double max_percent = 100.0 * max_error;
  layout.x = {"NME (% of the inter-ocular distance)", 0.0, max_percent, tick_step_percent(max_percent), "%g"};
  layout.y = {"fraction of images", 0.0, 1.0, 0.1, "%.1f"};
  // Cumulative curves rise to the upper left, which leaves the lower right free.
  layout.legend = apps::LegendCorner::LowerRight;
  return apps::draw_line_plot(series, layout);
}

}  // namespace facetrack::eval
