#include "hog_face_detector.hpp"

#include <dlib/image_processing/frontal_face_detector.h>
#include <dlib/image_transforms.h>

#include <algorithm>

#include "facetrack/core/error.hpp"

namespace facetrack {

struct HogFaceDetector::Impl {
  dlib::frontal_face_detector detector = dlib::get_frontal_face_detector();
};

HogFaceDetector::HogFaceDetector() : impl_(std::make_unique<Impl>()) {}
HogFaceDetector::~HogFaceDetector() = default;
HogFaceDetector::HogFaceDetector(HogFaceDetector&&) noexcept = default;
HogFaceDetector& HogFaceDetector::operator=(HogFaceDetector&&) noexcept = default;

std::vector<HogFace> HogFaceDetector::detect(const cv::Mat& gray, int upsample) {
  if (gray.empty() || gray.type() != CV_8U) throw Error("HOG face detector: the image must be 8-bit grey");
  dlib::array2d<unsigned char> image(gray.rows, gray.cols);
  for (int y = 0; y < gray.rows; ++y) std::copy_n(gray.ptr<unsigned char>(y), gray.cols, &image[y][0]);
  for (int i = 0; i < upsample; ++i) dlib::pyramid_up(image);

  std::vector<dlib::rect_detection> found;
  impl_->detector(image, found);
  // Back to `gray`: pyramid_up makes n pixels into N with resize_image, which maps the first and
  // last pixel centres onto each other, so the exact inverse is the scale (n - 1) / (N - 1).
  const double sx = (gray.cols - 1.0) / std::max<double>(image.nc() - 1.0, 1.0);
  const double sy = (gray.rows - 1.0) / std::max<double>(image.nr() - 1.0, 1.0);
  std::vector<HogFace> faces;
  for (const dlib::rect_detection& d : found) {
    // dlib's rectangles are inclusive of their right and bottom pixels.
    const dlib::rectangle& r = d.rect;
    faces.push_back(
        {cv::Rect2d(r.left() * sx, r.top() * sy, (r.right() - r.left() + 1) * sx, (r.bottom() - r.top() + 1) * sy),
         d.detection_confidence});
  }
  return faces;
}

}  // namespace facetrack
