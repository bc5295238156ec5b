#include <catch2/catch.hpp>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "facetrack/core/error.hpp"
#include "facetrack/core/image.hpp"
#include "test_data.hpp"

using namespace facetrack;
using facetrack::testing::TempDir;

TEST_CASE("to_gray8 accepts grey, colour, alpha, 16-bit and float images") {
  CHECK(to_gray8(cv::Mat(4, 4, CV_8U, cv::Scalar(7))).at<std::uint8_t>(0, 0) == 7);
  CHECK(to_gray8(cv::Mat(4, 4, CV_8UC3, cv::Scalar(100, 100, 100))).at<std::uint8_t>(0, 0) == 100);
  CHECK(to_gray8(cv::Mat(4, 4, CV_8UC4, cv::Scalar(50, 50, 50, 255))).at<std::uint8_t>(0, 0) == 50);
  CHECK(to_gray8(cv::Mat(4, 4, CV_16U, cv::Scalar(256 * 200))).at<std::uint8_t>(0, 0) == 200);
  CHECK(to_gray8(cv::Mat(4, 4, CV_32F, cv::Scalar(0.5))).at<std::uint8_t>(0, 0) == 128);
  CHECK_THROWS_AS(to_gray8(cv::Mat()), Error);
  CHECK_THROWS_AS(to_gray8(cv::Mat(4, 4, CV_8UC2)), Error);
}

TEST_CASE("read_gray_image reads 16-bit PNGs and names bad files") {
  TempDir dir;
  cv::imwrite((dir / "deep.png").string(), cv::Mat(3, 3, CV_16U, cv::Scalar(65535)));
  CHECK(read_gray_image(dir / "deep.png").at<std::uint8_t>(1, 1) == 255);
  std::ofstream(dir / "bad.jpg") << "nope";
  CHECK_THROWS_WITH(read_gray_image(dir / "bad.jpg"), Catch::Contains("bad.jpg") && Catch::Contains("cannot decode"));
  CHECK_THROWS_WITH(read_gray_image(dir / "none.jpg"), Catch::Contains("none.jpg") && Catch::Contains("not found"));
  std::ofstream(dir / "empty.png");
  CHECK_THROWS_AS(read_gray_image(dir / "empty.png"), Error);
}
