#pragma once
// dlib's HOG frontal face detector (dlib::get_frontal_face_detector: five HOG filters for faces
// looking ahead, to either side and rolled either way; no model file), the FaceDetector's
// fallback where the cascades find nothing. dlib's headers stay in hog_face_detector.cpp.

#include <memory>
#include <opencv2/core.hpp>
#include <vector>

namespace facetrack {

struct HogFace {
  cv::Rect2d box;      // dlib's box, in the searched image's pixels
  double score = 0.0;  // the detector's score (above 0: found)
};

class HogFaceDetector {
 public:
  HogFaceDetector();
  ~HogFaceDetector();
  HogFaceDetector(HogFaceDetector&&) noexcept;
  HogFaceDetector& operator=(HogFaceDetector&&) noexcept;

  // The faces in an 8-bit grey image, searched for on it enlarged `upsample` times by dlib's
  // pyramid_up (each about doubles it: the detector's window is 80 x 80 px, so smaller faces are
  // only found enlarged). Not const: dlib's scanner keeps scratch buffers.
  std::vector<HogFace> detect(const cv::Mat& gray, int upsample);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace facetrack
