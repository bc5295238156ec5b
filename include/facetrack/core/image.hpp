#pragma once
// Image input: everything the library processes is 8-bit single-channel (grey).

#include <filesystem>
#include <opencv2/core.hpp>
#include <vector>

namespace facetrack {

// Converts any image OpenCV holds (1, 3 or 4 channels; 8-, 16-bit or float) to 8-bit grey.
// 16-bit images are scaled by 1/256, float images are taken to be in [0, 1].
// Throws Error for an empty image or an unsupported depth.
cv::Mat to_gray8(const cv::Mat& image);

// The largest image the library reads: 16,384 pixels on a side (a 30,000 x 30,000 photo would
// take 2.7 GB to decode, and the face search over it would be as slow).
constexpr int kMaxImageSide = 16384;

// Reads an image file as 8-bit grey (any bit depth). Throws Error naming the file if it is
// missing, cannot be decoded, or is more than kMaxImageSide pixels on a side (JPEG, PNG, BMP and
// PNM are measured from their header, before they are decoded).
cv::Mat read_gray_image(const std::filesystem::path& path);

}  // namespace facetrack

namespace facetrack {

// The images of a set: every image file (.jpg .jpeg .png .bmp .tif .tiff .pgm .ppm, any case)
// in a folder, sorted by name; or, for a text file, one image per line ('#' comments and blank
// lines skipped), relative paths taken from `root` (default: the list file's folder), names
// without an extension completed with the first image extension that exists. Throws Error for
// a missing path or an empty set; listed files that do not exist are kept (the caller reports
// them per image).
std::vector<std::filesystem::path> list_images(const std::filesystem::path& folder_or_list,
                                               const std::filesystem::path& root = {});

}  // namespace facetrack
