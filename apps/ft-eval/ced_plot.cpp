#include "ced_plot.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "facetrack/error.hpp"
#include "facetrack/model_file.hpp"

namespace facetrack::eval {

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

cv::Point to_pixel(double error, double fraction, double max_error) {
  return {kArea.x + static_cast<int>(std::lround(error / max_error * kArea.width)),
          kArea.y + kArea.height - static_cast<int>(std::lround(fraction * kArea.height))};
}

// `text` centred horizontally on x, its baseline at y.
void put_text_centred(cv::Mat& image, const std::string& text, int x, int y, double scale) {
  int baseline = 0;
  const cv::Size size = cv::getTextSize(text, kFont, scale, 1, &baseline);
  cv::putText(image, text, {x - size.width / 2, y}, kFont, scale, kInk, 1, cv::LINE_AA);
}

// A round tick spacing (in %) giving at most ten intervals.
double tick_step_percent(double max_percent) {
  for (double step : {0.5, 1.0, 2.0, 2.5, 5.0, 10.0, 20.0, 25.0, 50.0})
    if (max_percent / step <= 10.0 + 1e-9) return step;
  return 100.0;
}

std::string format(const char* format, double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, format, value);
  return buffer;
}

void draw_x_axis(cv::Mat& image, double max_error) {
  const double max_percent = 100.0 * max_error;
  const double step = tick_step_percent(max_percent);
  for (int k = 0; k * step <= max_percent + 1e-9; ++k) {
    const double percent = k * step;
    const cv::Point bottom = to_pixel(percent / 100.0, 0.0, max_error);
    cv::line(image, to_pixel(percent / 100.0, 1.0, max_error), bottom, kGrid, 1);
    cv::line(image, bottom, bottom + cv::Point(0, 6), kInk, 1);
    put_text_centred(image, format("%g", percent), bottom.x, bottom.y + 24, kTickScale);
  }
  put_text_centred(image, "NME (% of the inter-ocular distance)", kArea.x + kArea.width / 2, kHeight - 38, kLabelScale);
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

void draw_y_axis(cv::Mat& image, double max_error) {
  for (int tenth = 0; tenth <= 10; ++tenth) {
    const cv::Point left = to_pixel(0.0, tenth / 10.0, max_error);
    cv::line(image, left, to_pixel(max_error, tenth / 10.0, max_error), kGrid, 1);
    cv::line(image, left, left - cv::Point(6, 0), kInk, 1);
    const std::string label = format("%.1f", tenth / 10.0);
    int baseline = 0;
    const cv::Size size = cv::getTextSize(label, kFont, kTickScale, 1, &baseline);
    cv::putText(image, label, {left.x - 10 - size.width, left.y + size.height / 2}, kFont, kTickScale, kInk, 1,
                cv::LINE_AA);
  }
  draw_vertical_label(image, "fraction of images");
}

void draw_curves(cv::Mat& image, const std::vector<PlotCurve>& curves, double max_error) {
  for (std::size_t c = 0; c < curves.size(); ++c) {
    std::vector<cv::Point> polyline;
    for (const auto& point : curves[c].points) polyline.push_back(to_pixel(point.error, point.fraction, max_error));
    cv::polylines(image, polyline, false, kPalette[c % kPalette.size()], 2, cv::LINE_AA);
  }
}

// In the lower right corner, which cumulative curves (rising to the upper left) leave free.
void draw_legend(cv::Mat& image, const std::vector<PlotCurve>& curves) {
  constexpr int kLine = 24;
  constexpr int kSample = 30;  // length of the colour sample
  std::vector<std::string> texts;
  int text_width = 0;
  for (const auto& curve : curves) {
    texts.push_back(curve.label + "  (AUC " + format("%.3f", curve.auc) + ")");
    int baseline = 0;
    text_width = std::max(text_width, cv::getTextSize(texts.back(), kFont, kTickScale, 1, &baseline).width);
  }
  const cv::Size box(text_width + kSample + 30, kLine * static_cast<int>(curves.size()) + 12);
  const cv::Rect frame(kArea.x + kArea.width - box.width - 12, kArea.y + kArea.height - box.height - 12, box.width,
                       box.height);
  cv::rectangle(image, frame, kPaper, cv::FILLED);
  cv::rectangle(image, frame, cv::Scalar(160, 160, 160), 1);
  for (std::size_t c = 0; c < curves.size(); ++c) {
    const int y = frame.y + 6 + kLine * static_cast<int>(c) + kLine / 2;
    const cv::Scalar colour = kPalette[c % kPalette.size()];
    cv::line(image, {frame.x + 10, y}, {frame.x + 10 + kSample, y}, colour, 2, cv::LINE_AA);
    cv::putText(image, texts[c], {frame.x + kSample + 20, y + 5}, kFont, kTickScale, kInk, 1, cv::LINE_AA);
  }
}

}  // namespace

cv::Mat draw_ced_plot(const std::vector<PlotCurve>& curves, double max_error) {
  cv::Mat image(kHeight, kWidth, CV_8UC3, kPaper);
  draw_x_axis(image, max_error);
  draw_y_axis(image, max_error);
  draw_curves(image, curves, max_error);
  cv::rectangle(image, kArea, kInk, 1);
  put_text_centred(image, "Cumulative error distribution", kWidth / 2, 36, 0.7);
  draw_legend(image, curves);
  return image;
}

void write_png(const std::filesystem::path& path, const cv::Mat& image) {
  std::vector<std::uint8_t> bytes;
  if (!cv::imencode(".png", image, bytes)) throw Error(path.string() + ": PNG encoding failed");
  write_file_atomically(path, bytes);
}

}  // namespace facetrack::eval
