#pragma once
// Face detection for initialisation: OpenCV's Viola-Jones cascades from Debian's opencv-data,
// frontal first and, where it finds nothing, the profile cascade on the image and its mirror,
// and then the frontal cascade on the image turned both ways (for tilted heads).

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
  // Where neither cascade finds a face, the frontal one searches the image turned by this many
  // degrees either way (0: never). The cascades tolerate only some head roll, and most of the
  // faces they miss are tilted beyond it (docs/results.md, "The rotated search").
  double rotated_search_degrees = 25.0;
  // The rotated search finds more false faces than the upright one, so a still-image fit from
  // one of its boxes counts only if its confidence (FitResult::confidence) reaches this: the
  // Tracker's threshold for a lost face (TrackerOptions::min_confidence), not tuned here.
  double rotated_min_confidence = 0.015;

  void validate() const;  // throws Error
};

struct FaceDetection {
  // The face's box in the image. With a rotation, the box is turned by that angle about its
  // centre (this is the box's size and centre; its sides are not the image's axes).
  cv::Rect2d box;
  enum class View { Frontal, LeftProfile, RightProfile } view = View::Frontal;
  int neighbours = 0;     // the cascade's support for the box (more is surer)
  double rotation = 0.0;  // radians, SimilarityTransform's sense; non-zero from the rotated search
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
  // The faces near `face` (the box of a face seen a moment ago, e.g. the bounding box of a lost
  // face's landmarks): the frontal and profile cascades over that box grown by its own size on
  // each side, for faces from half to twice its size, with the crop shrunk so that such a face
  // is about 100 px across. A tenth of detect()'s work or less on a tracker's re-detection, and
  // no rotated search; empty when nothing is there (then detect() the whole image). Largest first.
  std::vector<FaceDetection> detect_near(const cv::Mat& gray, const cv::Rect2d& face);

  const FaceDetectorOptions& options() const { return options_; }

 private:
  struct Cascades;
  FaceDetectorOptions options_;
  std::unique_ptr<Cascades> cascades_;
};

}  // namespace facetrack
