#pragma once
// dlib's HOG face detector and 68-point shape predictor, the peer the benchmarks measure
// against (peer_dlib on images, bench_video on the demo video).

#include <dlib/image_processing.h>
#include <dlib/image_processing/frontal_face_detector.h>

#include <filesystem>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "facetrack/core/geometry.hpp"

namespace facetrack::peer {

using RgbImage = dlib::array2d<dlib::rgb_pixel>;

RgbImage to_rgb(const cv::Mat& bgr);

// Throws Error when the model file is missing or not a shape predictor.
dlib::shape_predictor load_shape_predictor(const std::filesystem::path& model);

struct Detection {
  dlib::rectangle box;  // in the original image
  double confidence = 0.0;
};

// Every face found after `upsample` pyramid_up steps, mapped back to the image.
std::vector<Detection> detect_faces(dlib::frontal_face_detector& detector, const RgbImage& image, int upsample);

// The largest face found after `upsample` pyramid_up steps, mapped back to the image.
std::optional<Detection> detect_largest_face(dlib::frontal_face_detector& detector, const RgbImage& image,
                                             int upsample);

// dlib's parts as a Shape2D (already 0-based pixel centres).
Shape2D to_shape(const dlib::full_object_detection& parts);

}  // namespace facetrack::peer
