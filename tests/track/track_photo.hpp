#pragma once
// One real labelled photo from ../shared and the shipped model, for the tests of the tracker and
// the image aligner (which need the face detector, so synthetic faces will not do).

#include <opencv2/imgproc.hpp>
#include <optional>
#include <string>

#include "facetrack/core/image.hpp"
#include "facetrack/core/landmarks.hpp"
#include "facetrack/track/face_model.hpp"
#include "test_data.hpp"

namespace facetrack::testing {

struct LabelledPhoto {
  cv::Mat gray;
  Shape2D truth;
};

// The labelled photo data/300w-train/NAME.jpg; nullopt without ../shared.
inline std::optional<LabelledPhoto> shared_photo(const std::string& name) {
  const auto image = shared_data("data/300w-train/" + name + ".jpg");
  const auto pts = shared_data("data/300w-train/" + name + ".pts");
  if (!image || !pts) return std::nullopt;
  return LabelledPhoto{read_gray_image(*image), read_pts(*pts)};
}

// A frontal face (also the face detector's test photo).
inline std::optional<LabelledPhoto> frontal_photo() {
  return shared_photo("lfpw_trainset_image_0012");
}

// The shipped model (models/face68.ftm), loaded once.
inline const FaceModel& shipped_model() {
  static const FaceModel model = FaceModel::load(default_model_path());
  return model;
}

// `photo` moved by (dx, dy) pixels (the edges replicated), and its truth moved with it.
inline LabelledPhoto shifted(const LabelledPhoto& photo, double dx, double dy) {
  const cv::Mat move = (cv::Mat_<double>(2, 3) << 1, 0, dx, 0, 1, dy);
  LabelledPhoto out;
  cv::warpAffine(photo.gray, out.gray, move, photo.gray.size(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  out.truth = photo.truth;
  out.truth.col(0).array() += dx;
  out.truth.col(1).array() += dy;
  return out;
}

}  // namespace facetrack::testing
