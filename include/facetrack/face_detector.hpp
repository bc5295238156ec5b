#pragma once
// Face detection for initialisation: OpenCV's Viola-Jones cascades from Debian's opencv-data,
// frontal first and, where it finds nothing, the profile cascade on the image and its mirror.

#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace facetrack {

struct FaceDetectorOptions {
  std::filesystem::path frontal_cascade = "/usr/share/opencv4/haarcascades/haarcascade_frontalface_alt2.xml";
  // Empty disables the profile pass.
  std::filesystem::path profile_cascade = "/usr/share/opencv4/haarcascades/haarcascade_profileface.xml";
  double scale_factor = 1.1;
  int min_neighbours = 3;
  // The smallest face searched for, as a fraction of the image's shorter side (and at least
  // 24 px); smaller means slower.
  double min_face_fraction = 0.1;
  // Images are shrunk so that their longer side is at most this (speed); boxes are mapped back.
  int max_image_side = 640;

  void validate() const;  // throws Error
};

struct FaceDetection {
  cv::Rect2d box;
  enum class View { Frontal, LeftProfile, RightProfile } view = View::Frontal;
  int neighbours = 0;  // the cascade's support for the box (more is surer)
};

class FaceDetector {
 public:
  // Throws Error naming the cascade file if it cannot be loaded.
  explicit FaceDetector(FaceDetectorOptions options = {});
  ~FaceDetector();
  FaceDetector(FaceDetector&&) noexcept;
  FaceDetector& operator=(FaceDetector&&) noexcept;

  // All faces found in an 8-bit grey image, the largest first. (Not const: OpenCV's cascade
  // keeps scratch buffers; use one detector per thread.)
  std::vector<FaceDetection> detect(const cv::Mat& gray);

  const FaceDetectorOptions& options() const { return options_; }

 private:
  struct Cascades;
  FaceDetectorOptions options_;
  std::unique_ptr<Cascades> cascades_;
};

}  // namespace facetrack
