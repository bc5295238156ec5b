#include "dlib_peer.hpp"

#include <algorithm>
#include <cmath>

#include "facetrack/core/error.hpp"

namespace fs = std::filesystem;

namespace facetrack::peer {

RgbImage to_rgb(const cv::Mat& bgr) {
  RgbImage rgb(bgr.rows, bgr.cols);
  for (int y = 0; y < bgr.rows; ++y)
    for (int x = 0; x < bgr.cols; ++x) {
      const cv::Vec3b& p = bgr.at<cv::Vec3b>(y, x);
      rgb[y][x] = dlib::rgb_pixel(p[2], p[1], p[0]);
    }
  return rgb;
}

dlib::shape_predictor load_shape_predictor(const fs::path& model) {
  std::error_code ec;
  if (!fs::is_regular_file(model, ec))
    throw Error(model.string() + ": dlib's 68-point model not found (Debian package libdlib-data, or give --model)");
  dlib::shape_predictor predictor;
  try {
    dlib::deserialize(model.string()) >> predictor;
  } catch (const dlib::error& e) {
    throw Error(model.string() + ": not a dlib shape predictor: " + e.what());
  }
  return predictor;
}

// Every face the HOG detector finds, mapped back to the image. The detector's window is 80 x 80
// pixels, so smaller faces are only found on an enlarged image. Note that the second argument of
// detector(image, x) is an adjustment of the score threshold, not a number of upsamplings
// (that is a Python-API-only meaning), so the image is enlarged here with pyramid_up.
std::vector<Detection> detect_faces(dlib::frontal_face_detector& detector, const RgbImage& image, int upsample) {
  RgbImage enlarged;
  dlib::assign_image(enlarged, image);
  for (int i = 0; i < upsample; ++i) dlib::pyramid_up(enlarged);

  std::vector<dlib::rect_detection> detections;
  detector(enlarged, detections);

  // Back to the original image. pyramid_up makes n pixels into N = 2n + 1 or 2n + 2 with
  // resize_image, which maps the first and last pixel centres onto each other, so the exact
  // inverse is the scale (n - 1) / (N - 1), of which "divide by 2" is the approximation.
  const double sx = double(image.nc() - 1) / double(std::max<long>(enlarged.nc() - 1, 1));
  const double sy = double(image.nr() - 1) / double(std::max<long>(enlarged.nr() - 1, 1));
  std::vector<Detection> faces;
  for (const dlib::rect_detection& d : detections) {
    const dlib::rectangle& r = d.rect;
    const dlib::rectangle box(std::lround(r.left() * sx), std::lround(r.top() * sy), std::lround(r.right() * sx),
                              std::lround(r.bottom() * sy));
    faces.push_back(Detection{box, d.detection_confidence});
  }
  return faces;
}

std::optional<Detection> detect_largest_face(dlib::frontal_face_detector& detector, const RgbImage& image,
                                             int upsample) {
  const std::vector<Detection> faces = detect_faces(detector, image, upsample);
  if (faces.empty()) return std::nullopt;
  return *std::max_element(faces.begin(), faces.end(),
                           [](const Detection& a, const Detection& b) { return a.box.area() < b.box.area(); });
}

// dlib addresses pixel (x, y) as image[y][x] with x, y from 0, so its part(i) is already a
// 0-based pixel-centre position, the convention of Shape2D: no shift is needed (unlike the
// 1-based .pts files). Checked on the dev split: the mean signed offset from the truth is
// +0.08 px in y and -0.64 px in x. A 1-based/0-based mix-up would shift both axes alike, so the
// conventions agree; the x offset is the model's own bias (it stays whichever way the box is
// mapped back, and when the points are predicted on the enlarged image instead).
// part() is a whole-pixel dlib::point: the predictor rounds its positions, which adds about
// 0.4 px of noise per point (the mean distance to the nearest pixel centre).
Shape2D to_shape(const dlib::full_object_detection& parts) {
  Shape2D shape(parts.num_parts(), 2);
  for (unsigned long i = 0; i < parts.num_parts(); ++i) shape.row(i) << parts.part(i).x(), parts.part(i).y();
  return shape;
}

}  // namespace facetrack::peer
