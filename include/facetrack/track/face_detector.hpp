#pragma once
// Face detection for initialisation: OpenCV's Viola-Jones cascades from Debian's opencv-data,
// frontal first and, where it finds nothing, the profile cascade on the image and its mirror;
// where those find nothing, the frontal cascade on the image turned both ways (for tilted heads)
// and dlib's HOG frontal face detector.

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
  // The rotated search finds more false faces than the upright one, so a fit from one of its
  // boxes counts only if its confidence (FitResult::confidence) reaches this (ImageAligner, and
  // the Tracker's re-detection): the Tracker's threshold for a lost face until 2026-12-22
  // (TrackerOptions::min_confidence, now 0.01), not tuned here.
  double rotated_min_confidence = 0.015;
  // Where the upright cascades (frontal and profiles) find nothing, dlib's HOG frontal face
  // detector searches the image too, and its boxes follow the rotated search's (a user of the
  // boxes takes the first that fits; see detect()). It finds most of the faces the cascades miss,
  // for about 10 ms per 640-px image (docs/results.md, "The HOG fallback"); its boxes are mapped
  // to the frontal cascade's (the model's box placement and start regressor learned from those).
  // false: the cascades only, as before.
  bool hog_fallback = true;
  // The HOG detector's window is 80 px: images whose longer side (after the max_image_side
  // shrink) is at most this are searched enlarged twice over, for faces of 40-80 px, at about four
  // times the time. 0 (the default): never. On the training photos enlarging the small ones (at
  // most 400 px, 42% of them) found no face more, and enlarging all of them one in 1,812, while a
  // lost face's whole-frame search at 360 x 288 took 50 ms instead of 30 (docs/results.md).
  int hog_upsample_max_side = 0;

  void validate() const;  // throws Error
};

struct FaceDetection {
  // The face's box in the image. With a rotation, the box is turned by that angle about its
  // centre (this is the box's size and centre; its sides are not the image's axes).
  cv::Rect2d box;
  enum class View { Frontal, LeftProfile, RightProfile } view = View::Frontal;
  int neighbours = 0;     // the cascade's support for the box (more is surer)
  double rotation = 0.0;  // radians, SimilarityTransform's sense; non-zero from the rotated search
  // Which detector found it: a cascade, or the HOG fallback (then `view` is Frontal, `neighbours`
  // 0, and `box` is the frontal cascade's box for that face).
  enum class Source { Cascade, Hog } source = Source::Cascade;
};

class FaceDetector {
 public:
  // Throws Error naming the cascade file if it cannot be loaded.
  explicit FaceDetector(FaceDetectorOptions options = {});
  ~FaceDetector();
  FaceDetector(FaceDetector&&) noexcept;
  FaceDetector& operator=(FaceDetector&&) noexcept;

  // All faces found in an 8-bit grey image: the upright cascades' boxes, the largest first; where
  // they find none, the rotated search's, the largest first, then the HOG fallback's, the largest
  // first. ImageAligner and Tracker fit the first box, skipping boxes of the rotated search whose
  // fit is not confident enough. (Not const: OpenCV's cascade and dlib's scanner keep scratch
  // buffers; use one detector per thread.)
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
