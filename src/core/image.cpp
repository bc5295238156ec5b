#include "facetrack/image.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "facetrack/error.hpp"

namespace facetrack {

cv::Mat to_gray8(const cv::Mat& image) {
  if (image.empty()) throw Error("empty image");
  cv::Mat gray;
  switch (image.channels()) {
    case 1:
      gray = image;
      break;
    case 3:
      cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
      break;
    case 4:
      cv::cvtColor(image, gray, cv::COLOR_BGRA2GRAY);
      break;
    default:
      throw Error("unsupported image with " + std::to_string(image.channels()) + " channels");
  }
  cv::Mat out;
  switch (gray.depth()) {
    case CV_8U:
      out = gray;
      break;
    case CV_16U:
      gray.convertTo(out, CV_8U, 1.0 / 256.0);
      break;
    case CV_32F:
    case CV_64F:
      gray.convertTo(out, CV_8U, 255.0);
      break;
    default:
      throw Error("unsupported image depth (only 8-bit, 16-bit and float images are read)");
  }
  return out;
}

cv::Mat read_gray_image(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw Error(path.string() + ": image file not found");
  cv::Mat image;
  try {
    image = cv::imread(path.string(), cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR);
  } catch (const cv::Exception& e) {
    throw Error(path.string() + ": cannot decode image (" + e.msg + ")");
  }
  if (image.empty()) throw Error(path.string() + ": cannot decode image (unknown format or corrupt file)");
  try {
    return to_gray8(image);
  } catch (const Error& e) {
    throw Error(path.string() + ": " + e.what());
  }
}

}  // namespace facetrack
