#include <sys/stat.h>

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
  REQUIRE(::mkfifo((dir / "pipe.png").c_str(), 0600) == 0);
  CHECK_THROWS_WITH(read_gray_image(dir / "pipe.png"), Catch::Contains("pipe.png: image file is not a regular file"));
}

namespace {

// A PNG that is only its signature and header chunk (IHDR), saying `width` x `height`: enough for
// a reader of the header, not for a decoder.
std::string png_header_only(std::uint32_t width, std::uint32_t height) {
  auto big_endian = [](std::uint32_t v) {
    return std::string{static_cast<char>(v >> 24), static_cast<char>(v >> 16), static_cast<char>(v >> 8),
                       static_cast<char>(v)};
  };
  std::string png = "\x89PNG\r\n\x1a\n";
  png += big_endian(13) + "IHDR" + big_endian(width) + big_endian(height);
  png += std::string("\x08\x02\x00\x00\x00", 5);  // 8-bit RGB, no interlace
  png += big_endian(0);                           // the CRC (not checked by the header reader)
  return png;
}

}  // namespace

// Issue 20: a 30,000 x 30,000 image was decoded (2.7 GB) and searched.
TEST_CASE("read_gray_image refuses an image past the size limit from its header, before decoding it") {
  TempDir dir;
  std::ofstream(dir / "huge.png", std::ios::binary) << png_header_only(30000, 30000);
  CHECK_THROWS_WITH(read_gray_image(dir / "huge.png"),
                    Catch::Contains("huge.png: the image is 30000 x 30000 pixels, more than the limit of 16384"));
  std::ofstream(dir / "wide.png", std::ios::binary) << png_header_only(20000, 16);
  CHECK_THROWS_WITH(read_gray_image(dir / "wide.png"),
                    Catch::Contains("wide.png: the image is 20000 x 16 pixels, more than the limit of 16384"));
  std::ofstream(dir / "tall.png", std::ios::binary) << png_header_only(16, kMaxImageSide + 1);
  CHECK_THROWS_WITH(read_gray_image(dir / "tall.png"), Catch::Contains("16 x 16385 pixels"));
  // A JPEG's frame header, after another segment.
  std::string jpeg = "\xff\xd8\xff\xe0" + std::string("\x00\x04\x00\x00", 4);
  jpeg += "\xff\xc0" + std::string("\x00\x11\x08\x75\x30\x75\x30\x03", 8);  // 30000 x 30000, 3 components
  std::ofstream(dir / "huge.jpg", std::ios::binary) << jpeg;
  CHECK_THROWS_WITH(read_gray_image(dir / "huge.jpg"), Catch::Contains("huge.jpg: the image is 30000 x 30000 pixels"));
  // Within the limit, the same truncated file is a decoding error.
  std::ofstream(dir / "small.png", std::ios::binary) << png_header_only(64, 64);
  CHECK_THROWS_WITH(read_gray_image(dir / "small.png"), Catch::Contains("small.png: cannot decode image"));
}
