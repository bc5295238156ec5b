#include "facetrack/core/image.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "facetrack/core/dataset.hpp"
#include "facetrack/core/error.hpp"
#include "facetrack/core/input_file.hpp"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <fstream>
#include <optional>
#include <utility>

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

namespace {

void check_image_size(const std::filesystem::path& path, long width, long height) {
  if (width > kMaxImageSide || height > kMaxImageSide)
    throw Error(path.string() + ": the image is " + std::to_string(width) + " x " + std::to_string(height) +
                " pixels, more than the limit of " + std::to_string(kMaxImageSide) + " on a side (scale it down)");
}

long big_endian(const unsigned char* p, int bytes) {
  long value = 0;
  for (int i = 0; i < bytes; ++i) value = value * 256 + p[i];
  return value;
}

// The size a JPEG's frame header (SOFn) states, found by walking the segments from the start.
std::optional<std::pair<long, long>> jpeg_size(std::istream& in) {
  unsigned char segment[9];
  in.seekg(2);  // past the SOI marker
  for (int segments = 0; segments < 1000 && in.read(reinterpret_cast<char*>(segment), 4); ++segments) {
    if (segment[0] != 0xff) return std::nullopt;
    const int marker = segment[1];
    const bool frame_header = marker >= 0xc0 && marker <= 0xcf && marker != 0xc4 && marker != 0xc8 && marker != 0xcc;
    if (frame_header) {
      if (!in.read(reinterpret_cast<char*>(segment + 4), 5)) return std::nullopt;
      return std::make_pair(big_endian(segment + 7, 2), big_endian(segment + 5, 2));
    }
    in.seekg(big_endian(segment + 2, 2) - 2, std::ios::cur);  // the segment's length counts itself
  }
  return std::nullopt;
}

// The size a PNG's or a JPEG's header states, read without decoding the image; nullopt for other
// formats and headers that do not parse (the decoder then says what is wrong).
std::optional<std::pair<long, long>> header_size(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  unsigned char start[24] = {};
  in.read(reinterpret_cast<char*>(start), sizeof start);
  const std::streamsize got = in.gcount();
  in.clear();
  // PNG: the signature, then the IHDR chunk first: width and height big-endian at bytes 16, 20.
  if (got == sizeof start && std::memcmp(start, "\x89PNG\r\n\x1a\n", 8) == 0 && std::memcmp(start + 12, "IHDR", 4) == 0)
    return std::make_pair(big_endian(start + 16, 4), big_endian(start + 20, 4));
  if (got >= 2 && start[0] == 0xff && start[1] == 0xd8) return jpeg_size(in);
  return std::nullopt;
}

}  // namespace

cv::Mat read_gray_image(const std::filesystem::path& path) {
  require_regular_file(path, "image file");  // a pipe would block the decoder
  // The size from the header first, so that a huge PNG or JPEG is refused before gigabytes are
  // decoded; other formats are checked once decoded.
  if (const auto size = header_size(path)) check_image_size(path, size->first, size->second);
  cv::Mat image;
  try {
    image = cv::imread(path.string(), cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR);
  } catch (const cv::Exception& e) {
    throw Error(path.string() + ": cannot decode image (" + e.msg + ")");
  }
  if (image.empty()) throw Error(path.string() + ": cannot decode image (unknown format or corrupt file)");
  check_image_size(path, image.cols, image.rows);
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
