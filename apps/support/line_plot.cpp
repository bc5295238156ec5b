#include "line_plot.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "facetrack/core/error.hpp"
#include "facetrack/core/output_file.hpp"

namespace facetrack::apps {

namespace {

constexpr int kWidth = 900;
constexpr int kHeight = 620;
const cv::Rect kArea(90, 60, 780, 470);  // the plotting area; the margins hold the labels
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kTickScale = 0.45;
constexpr double kLabelScale = 0.55;
const cv::Scalar kInk(40, 40, 40);
const cv::Scalar kGrid(228, 228, 228);
const cv::Scalar kPaper(255, 255, 255);

// The "tab10" colours (BGR): distinct, and readable when printed in grey.
const std::array<cv::Scalar, 10> kPalette{{{180, 119, 31},
                                           {14, 127, 255},
                                           {44, 160, 44},
                                           {40, 39, 214},
                                           {189, 103, 148},
                                           {75, 86, 140},
                                           {194, 119, 227},
                                           {127, 127, 127},
                                           {34, 189, 188},
                                           {207, 190, 23}}};

cv::Point to_pixel(const cv::Point2d& p, const PlotLayout& layout) {
  const double fx = std::clamp((p.x - layout.x.min) / (layout.x.max - layout.x.min), 0.0, 1.0);
  const double fy = std::clamp((p.y - layout.y.min) / (layout.y.max - layout.y.min), 0.0, 1.0);
  return {kArea.x + static_cast<int>(std::lround(fx * kArea.width)),
          kArea.y + kArea.height - static_cast<int>(std::lround(fy * kArea.height))};
}

// `text` centred horizontally on x, its baseline at y.
void put_text_centred(cv::Mat& image, const std::string& text, int x, int y, double scale) {
  int baseline = 0;
  const cv::Size size = cv::getTextSize(text, kFont, scale, 1, &baseline);
  cv::putText(image, text, {x - size.width / 2, y}, kFont, scale, kInk, 1, cv::LINE_AA);
}

std::string format(const std::string& format, double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, format.c_str(), value);
  return buffer;
}

// The tick values of an axis: multiples of its tick from min to max (a few dozen at most).
std::vector<double> ticks(const PlotAxis& axis) {
  std::vector<double> values;
  const double first = std::ceil(axis.min / axis.tick - 1e-9);
  for (int k = 0; k < 60; ++k) {
    double v = (first + k) * axis.tick;
    if (v > axis.max + 1e-9 * axis.tick) break;
    if (std::abs(v) < 1e-9 * axis.tick) v = 0.0;  // no "-0" label
    values.push_back(v);
  }
  return values;
}

void draw_x_axis(cv::Mat& image, const PlotLayout& layout) {
  for (double v : ticks(layout.x)) {
    const cv::Point bottom = to_pixel({v, layout.y.min}, layout);
    cv::line(image, to_pixel({v, layout.y.max}, layout), bottom, kGrid, 1);
    cv::line(image, bottom, bottom + cv::Point(0, 6), kInk, 1);
    put_text_centred(image, format(layout.x.format, v), bottom.x, bottom.y + 24, kTickScale);
  }
  put_text_centred(image, layout.x.label, kArea.x + kArea.width / 2, kHeight - 38, kLabelScale);
}

// Text drawn upright into its own image, turned a quarter, and pasted left of the axis.
void draw_vertical_label(cv::Mat& image, const std::string& text) {
  int baseline = 0;
  const cv::Size size = cv::getTextSize(text, kFont, kLabelScale, 1, &baseline);
  cv::Mat upright(size.height + baseline + 4, size.width + 4, CV_8UC3, kPaper);
  cv::putText(upright, text, {2, size.height + 2}, kFont, kLabelScale, kInk, 1, cv::LINE_AA);
  cv::Mat turned;
  cv::rotate(upright, turned, cv::ROTATE_90_COUNTERCLOCKWISE);
  const int top = kArea.y + (kArea.height - turned.rows) / 2;
  turned.copyTo(image(cv::Rect(14, top, turned.cols, turned.rows)));
}

void draw_y_axis(cv::Mat& image, const PlotLayout& layout) {
  for (double v : ticks(layout.y)) {
    const cv::Point left = to_pixel({layout.x.min, v}, layout);
    cv::line(image, left, to_pixel({layout.x.max, v}, layout), kGrid, 1);
    cv::line(image, left, left - cv::Point(6, 0), kInk, 1);
    const std::string label = format(layout.y.format, v);
    int baseline = 0;
    const cv::Size size = cv::getTextSize(label, kFont, kTickScale, 1, &baseline);
    cv::putText(image, label, {left.x - 10 - size.width, left.y + size.height / 2}, kFont, kTickScale, kInk, 1,
                cv::LINE_AA);
  }
  draw_vertical_label(image, layout.y.label);
}

void draw_series(cv::Mat& image, const std::vector<PlotSeries>& series, const PlotLayout& layout) {
  for (std::size_t s = 0; s < series.size(); ++s) {
    const cv::Scalar colour = kPalette[s % kPalette.size()];
    std::vector<cv::Point> polyline;
    for (const auto& point : series[s].points) polyline.push_back(to_pixel(point, layout));
    cv::polylines(image, polyline, false, colour, 2, cv::LINE_AA);
    if (series[s].markers)
      for (const auto& p : polyline) cv::circle(image, p, 5, colour, cv::FILLED, cv::LINE_AA);
  }
}

void draw_legend(cv::Mat& image, const std::vector<PlotSeries>& series, LegendCorner corner) {
  constexpr int kLine = 24;
  constexpr int kSample = 30;  // length of the colour sample
  int text_width = 0;
  for (const auto& s : series) {
    int baseline = 0;
    text_width = std::max(text_width, cv::getTextSize(s.label, kFont, kTickScale, 1, &baseline).width);
  }
  const cv::Size box(text_width + kSample + 30, kLine * static_cast<int>(series.size()) + 12);
  const int top = corner == LegendCorner::LowerRight ? kArea.y + kArea.height - box.height - 12 : kArea.y + 12;
  const cv::Rect frame(kArea.x + kArea.width - box.width - 12, top, box.width, box.height);
  cv::rectangle(image, frame, kPaper, cv::FILLED);
  cv::rectangle(image, frame, cv::Scalar(160, 160, 160), 1);
  for (std::size_t s = 0; s < series.size(); ++s) {
    const int y = frame.y + 6 + kLine * static_cast<int>(s) + kLine / 2;
    const cv::Scalar colour = kPalette[s % kPalette.size()];
    cv::line(image, {frame.x + 10, y}, {frame.x + 10 + kSample, y}, colour, 2, cv::LINE_AA);
    if (series[s].markers) cv::circle(image, {frame.x + 10 + kSample / 2, y}, 5, colour, cv::FILLED, cv::LINE_AA);
    cv::putText(image, series[s].label, {frame.x + kSample + 20, y + 5}, kFont, kTickScale, kInk, 1, cv::LINE_AA);
  }
}

}  // namespace

cv::Mat draw_line_plot(const std::vector<PlotSeries>& series, const PlotLayout& layout) {
  if (!(layout.x.max > layout.x.min && layout.y.max > layout.y.min && layout.x.tick > 0 && layout.y.tick > 0))
    throw Error("plot: empty axis range or non-positive tick");
  cv::Mat image(kHeight, kWidth, CV_8UC3, kPaper);
  draw_x_axis(image, layout);
  draw_y_axis(image, layout);
  draw_series(image, series, layout);
  cv::rectangle(image, kArea, kInk, 1);
  put_text_centred(image, layout.title, kWidth / 2, 36, 0.7);
  if (!series.empty()) draw_legend(image, series, layout.legend);
  return image;
}

void write_png(const std::filesystem::path& path, const cv::Mat& image) {
  std::vector<std::uint8_t> bytes;
  if (!cv::imencode(".png", image, bytes)) throw Error(path.string() + ": PNG encoding failed");
  write_file_atomically(path, bytes);
}

}  // namespace facetrack::apps
