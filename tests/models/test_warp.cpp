#include <catch2/catch.hpp>
#include <cmath>
#include <opencv2/core.hpp>

#include "facetrack/models/piecewise_affine_warp.hpp"
#include "model_fixtures.hpp"

using namespace facetrack;
using namespace facetrack::testing;

namespace {

// The frame: the synthetic face placed in a 110 x 110 frame.
PiecewiseAffineWarp make_frame() {
  const Shape2D reference = synthetic_face(55, 50);
  return PiecewiseAffineWarp(reference, delaunay_triangulation(reference), cv::Size(110, 110));
}

cv::Mat pattern_image(cv::Size size, bool linear) {
  cv::Mat image(size, CV_32F);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x)
      image.at<float>(y, x) = linear ? static_cast<float>(0.5 * x + 0.25 * y + 3.0)
                                     : static_cast<float>(128 + 60 * std::sin(x / 9.0) * std::cos(y / 13.0));
  return image;
}

}  // namespace

TEST_CASE("Delaunay triangulation of the face covers it with consistent triangles") {
  const Shape2D face = synthetic_face();
  const auto triangles = delaunay_triangulation(face);
  // A triangulation of n points with h on the hull has 2n - 2 - h triangles.
  CHECK(triangles.size() > 90);
  CHECK(triangles.size() < 2 * 68);
  for (const auto& t : triangles) {
    const Eigen::Vector2d a = face.row(t[0]), b = face.row(t[1]), c = face.row(t[2]);
    CHECK((b - a).x() * (c - a).y() - (b - a).y() * (c - a).x() > 0);
  }
}

TEST_CASE("the warp of an image under a known affine motion is exact for linear images") {
  const PiecewiseAffineWarp warp = make_frame();
  REQUIRE(warp.pixels().size() > 3000);
  // The face in the image is the frame's shape moved by an affine map A.
  Eigen::Matrix2d A;
  A << 1.3, 0.2, -0.15, 1.1;
  const Eigen::Vector2d t(40.0, 25.0);
  Shape2D shape(68, 2);
  for (int i = 0; i < 68; ++i) shape.row(i) = (A * warp.reference().row(i).transpose() + t).transpose();

  const cv::Mat image = pattern_image(cv::Size(260, 240), true);
  const cv::Mat frame = warp.warp(image, shape);
  double worst = 0.0;
  for (const auto& px : warp.pixels()) {
    const Eigen::Vector2d p = A * Eigen::Vector2d(px.x, px.y) + t;
    const double expected = 0.5 * p.x() + 0.25 * p.y() + 3.0;
    worst = std::max(worst, std::abs(frame.at<float>(px.y, px.x) - expected));
  }
  CHECK(worst < 1e-3);

  // On a non-linear pattern it agrees with the pattern up to bilinear interpolation error.
  const cv::Mat wavy = pattern_image(cv::Size(260, 240), false);
  const cv::Mat frame2 = warp.warp(wavy, shape);
  double worst2 = 0.0;
  for (const auto& px : warp.pixels()) {
    const Eigen::Vector2d p = A * Eigen::Vector2d(px.x, px.y) + t;
    const double expected = 128 + 60 * std::sin(p.x() / 9.0) * std::cos(p.y() / 13.0);
    worst2 = std::max(worst2, std::abs(frame2.at<float>(px.y, px.x) - expected));
  }
  CHECK(worst2 < 0.5);
}

TEST_CASE("warping to the frame and back is the identity inside the hull") {
  const PiecewiseAffineWarp warp = make_frame();
  // A deformed face, smaller than the frame so that the frame over-samples it.
  Shape2D shape = synthetic_face(90, 80) * 0.8;
  shape.row(57) += Eigen::RowVector2d(0, 4);
  shape.row(8) += Eigen::RowVector2d(3, 5);
  const cv::Mat image = pattern_image(cv::Size(200, 180), false);
  const cv::Mat frame = warp.warp(image, shape);
  cv::Mat coverage;
  const cv::Mat back = warp.warp_back(frame, shape, image.size(), &coverage);
  REQUIRE(cv::countNonZero(coverage) > 2000);
  cv::Mat difference;
  cv::absdiff(back, image, difference);
  const double mean_error = cv::mean(difference, coverage)[0];
  double max_error = 0;
  cv::minMaxLoc(difference, nullptr, &max_error, nullptr, nullptr, coverage);
  CHECK(mean_error < 0.3);  // grey levels, of a 120-level pattern
  CHECK(max_error < 3.0);
}

TEST_CASE("sample() reads the same values as warp() at the chosen pixels") {
  const PiecewiseAffineWarp warp = make_frame();
  const Shape2D shape = synthetic_face(100, 90);
  const cv::Mat image = pattern_image(cv::Size(200, 200), false);
  const cv::Mat frame = warp.warp(image, shape);
  const std::vector<int> chosen{0, 10, 500, static_cast<int>(warp.pixels().size()) - 1};
  const Eigen::VectorXf values = warp.sample(image, shape, chosen);
  for (std::size_t i = 0; i < chosen.size(); ++i) {
    const auto& px = warp.pixels()[chosen[i]];
    CHECK(values(static_cast<Eigen::Index>(i)) == frame.at<float>(px.y, px.x));
  }
}

// A reference corner far outside the frame clips to its edge before it is made an int (the
// conversion of -7.8e232 was undefined behaviour, found by fuzz_face_model).
TEST_CASE("a warp whose triangle reaches far outside the frame covers only the frame") {
  Shape2D reference(3, 2);
  reference << 1, 1, 8, 1, -7.8e232, 8;
  const PiecewiseAffineWarp warp(reference, {{0, 1, 2}}, cv::Size(10, 10));
  for (const auto& pixel : warp.pixels()) {
    CHECK(pixel.x >= 0);
    CHECK(pixel.x < 10);
    CHECK(pixel.y >= 0);
    CHECK(pixel.y < 10);
  }
}
