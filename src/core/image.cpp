#include "facetrack/core/image.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "facetrack/core/dataset.hpp"
#include "facetrack/core/error.hpp"

#include <algorithm>
#include <cctype>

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

namespace facetrack {

namespace {

bool is_image_extension(std::string ext) {
  for (auto& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".jpg" || ext == ".jpeg" || ext == ".png" || ext == ".bmp" || ext == ".tif" || ext == ".tiff" ||
         ext == ".pgm" || ext == ".ppm";
}

}  // namespace

std::vector<std::filesystem::path> list_images(const std::filesystem::path& folder_or_list,
                                               const std::filesystem::path& root) {
  namespace fs = std::filesystem;
  std::error_code ec;
  std::vector<fs::path> images;
  if (fs::is_directory(folder_or_list, ec)) {
    for (const auto& entry : fs::directory_iterator(folder_or_list))
      if (entry.is_regular_file() && is_image_extension(entry.path().extension().string()))
        images.push_back(entry.path());
    std::sort(images.begin(), images.end());
    if (images.empty()) throw Error(folder_or_list.string() + ": no images in this folder");
    return images;
  }
  if (!fs::is_regular_file(folder_or_list, ec)) throw Error(folder_or_list.string() + ": no such folder or list file");
  if (is_image_extension(folder_or_list.extension().string())) return {folder_or_list};
  const fs::path base = root.empty() ? folder_or_list.parent_path() : root;
  for (const auto& name : read_name_list(folder_or_list)) {
    fs::path p = fs::path(name).is_absolute() ? fs::path(name) : base / name;
    if (!is_image_extension(p.extension().string())) {
      for (const char* ext : {".jpg", ".png", ".jpeg", ".bmp"}) {
        fs::path candidate = p;
        candidate += ext;
        if (fs::is_regular_file(candidate, ec)) {
          p = candidate;
          break;
        }
      }
    }
    images.push_back(p);
  }
  if (images.empty()) throw Error(folder_or_list.string() + ": the list names no images");
  return images;
}

}  // namespace facetrack
