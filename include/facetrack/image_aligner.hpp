#pragma once
// Landmarks in a still image: detect the face, place the mean shape in the box, fit.

#include <opencv2/core.hpp>

#include "facetrack/face_detector.hpp"
#include "facetrack/face_model.hpp"
#include "facetrack/fitter.hpp"

namespace facetrack {

struct ImageAlignment {
  bool found = false;  // false: no face detected (fit is then empty)
  FaceDetection detection;
  FitResult fit;
};

class ImageAligner {
 public:
  // `model` must outlive the aligner.
  explicit ImageAligner(const FaceModel& model, FitOptions fit_options = {}, FaceDetectorOptions detector_options = {});

  // The largest face of an 8-bit grey image.
  ImageAlignment align(const cv::Mat& gray);
  // Fits from a given detection box (for comparisons on the same detections).
  ImageAlignment align_in_box(const cv::Mat& gray, const FaceDetection& detection) const;

  FaceDetector& detector() { return detector_; }

 private:
  const FaceModel& model_;
  Fitter fitter_;
  FaceDetector detector_;
};

}  // namespace facetrack
