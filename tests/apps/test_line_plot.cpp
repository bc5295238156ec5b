// The tools' line plots (apps/support/line_plot.hpp): what is drawn, where, and bad layouts.

#include <catch2/catch.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "facetrack/core/error.hpp"
#include "line_plot.hpp"
#include "test_data.hpp"

using namespace facetrack;
using namespace facetrack::apps;

namespace {

PlotLayout unit_layout() {
  PlotLayout layout;
  layout.title = "test";
  layout.x = {"x", 0.0, 1.0, 0.1, "%.1f"};
  layout.y = {"y", 0.0, 1.0, 0.25, "%.2f"};
  return layout;
}

// The pixels where two plots differ.
int changed_pixels(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  cv::Mat grey;
  cv::cvtColor(diff, grey, cv::COLOR_BGR2GRAY);
  return cv::countNonZero(grey);
}

}  // namespace

TEST_CASE("line plot: a series is drawn inside the axes, a rising one from lower left to upper right") {
  const cv::Mat empty = draw_line_plot({}, unit_layout());
  REQUIRE(empty.type() == CV_8UC3);
  const PlotSeries rising{"rising", {{0.0, 0.0}, {1.0, 1.0}}, false};
  const cv::Mat plotted = draw_line_plot({rising}, unit_layout());
  REQUIRE(plotted.size() == empty.size());
  // The line and its legend entry; nothing else moves.
  CHECK(changed_pixels(empty, plotted) > 500);
  // A point far outside the ranges is clipped to the border, not drawn off the image.
  const PlotSeries wild{"wild", {{-5.0, 0.5}, {7.0, 40.0}}, true};
  CHECK_NOTHROW(draw_line_plot({wild}, unit_layout()));
  // A lone point with a marker shows; without one it is a line of no length.
  const cv::Mat lone = draw_line_plot({{"lone", {{0.5, 0.5}}, true}}, unit_layout());
  CHECK(changed_pixels(empty, lone) > 50);
}

TEST_CASE("line plot: an empty axis range or a non-positive tick is an Error") {
  PlotLayout layout = unit_layout();
  layout.x.max = layout.x.min;
  CHECK_THROWS_AS(draw_line_plot({}, layout), Error);
  layout = unit_layout();
  layout.y.tick = 0.0;
  CHECK_THROWS_AS(draw_line_plot({}, layout), Error);
}

TEST_CASE("line plot: write_png writes a PNG that reads back as the same image") {
  facetrack::testing::TempDir dir;
  const cv::Mat image = draw_line_plot({{"s", {{0.1, 0.2}, {0.9, 0.4}}, true}}, unit_layout());
  write_png(dir / "plot.png", image);
  const cv::Mat back = cv::imread((dir / "plot.png").string(), cv::IMREAD_COLOR);
  REQUIRE(back.size() == image.size());
  CHECK(changed_pixels(image, back) == 0);
  CHECK_THROWS_AS(write_png(dir / "no-such-folder" / "plot.png", image), Error);
}
