#pragma once
// Line plots for the tools' figures (the cumulative error curves of ft-eval, the texture-weight
// sweep of bench_fit): axes with round ticks, a grid, one colour per series and a legend, drawn
// with OpenCV only.

#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace facetrack::apps {

struct PlotSeries {
  std::string label;                // the legend's text
  std::vector<cv::Point2d> points;  // in axis units, drawn joined in this order
  bool markers = false;             // also a dot at every point (a lone point needs it)
};

struct PlotAxis {
  std::string label;
  double min = 0.0, max = 1.0;
  double tick = 0.1;          // spacing of the ticks and grid lines, in axis units
  std::string format = "%g";  // printf format of the tick labels
};

enum class LegendCorner { LowerRight, UpperRight };

struct PlotLayout {
  std::string title;
  PlotAxis x, y;
  LegendCorner legend = LegendCorner::LowerRight;
};

// A BGR image; points outside the axes' ranges are clipped to the plotting area.
cv::Mat draw_line_plot(const std::vector<PlotSeries>& series, const PlotLayout& layout);

// Encodes to PNG in memory and writes it with write_file_atomically. Throws Error.
void write_png(const std::filesystem::path& path, const cv::Mat& image);

}  // namespace facetrack::apps
