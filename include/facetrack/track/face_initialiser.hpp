#pragma once
// From a face detector's box to the fitter's starting point: where the mean shape lands, and
// how large it is, for the boxes of *this* detector (learned from labelled images at training,
// because every detector draws its boxes differently).

#include <cstdint>
#include <functional>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "facetrack/core/dataset.hpp"
#include "facetrack/core/section_tag.hpp"
#include "facetrack/models/shape_model.hpp"
#include "facetrack/track/face_detector.hpp"

namespace facetrack {

class ModelFile;

// The mean shape's pose relative to a box: scale = scale_per_width * width, centre =
// (x + centre_x * width, y + centre_y * height).
struct BoxPlacement {
  double scale_per_width = 0.0;
  double centre_x = 0.5;
  double centre_y = 0.5;
  int samples = 0;  // training faces it was learned from
};

class FaceInitialiser {
 public:
  FaceInitialiser() = default;
  FaceInitialiser(BoxPlacement frontal, BoxPlacement profile, double training_detection_rate);

  // Zero shape parameters and the pose of the mean shape in the box. Right profiles use the
  // mirror of the left profile placement.
  ShapeParameters initial(const FaceDetection& detection) const;

  const BoxPlacement& frontal() const { return frontal_; }
  const BoxPlacement& profile() const { return profile_; }
  // The fraction of training faces the detector found (matched to the labels).
  double training_detection_rate() const { return detection_rate_; }
  bool empty() const { return frontal_.samples == 0; }

  static constexpr SectionTag kSectionTag = make_tag("INIT");
  static constexpr std::uint32_t kSectionVersion = 1;
  void write(ModelFile& file) const;                   // section kSectionTag
  static FaceInitialiser read(const ModelFile& file);  // throws Error if missing or malformed

 private:
  BoxPlacement frontal_, profile_;
  double detection_rate_ = 0.0;
};

// The detection that belongs to a labelled face: the one with the largest overlap with the
// landmarks' bounding box that contains the landmarks' centre; -1 if none.
int match_detection(const std::vector<FaceDetection>& detections, const Shape2D& truth);

// Runs the detector over the labelled images (in parallel, one detector per thread; without its
// rotated search, whose boxes are turned at run time) and learns the placements.
// `progress(done, total)` is optional. When `matched` is given it receives, per image, the
// detection matched to its labels (std::nullopt where the detector missed the face), for training
// what comes after the placement (the start regressor).
FaceInitialiser train_face_initialiser(const std::vector<LabelledImage>& images, const ShapeModel& shape_model,
                                       const FaceDetectorOptions& detector_options,
                                       const std::function<void(int, int)>& progress = {},
                                       std::vector<std::optional<FaceDetection>>* matched = nullptr);

}  // namespace facetrack
