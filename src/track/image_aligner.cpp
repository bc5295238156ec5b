#include "facetrack/image_aligner.hpp"

namespace facetrack {

ImageAligner::ImageAligner(const FaceModel& model, FitOptions fit_options, FaceDetectorOptions detector_options)
    : model_(model),
      fitter_(model.shape, model.patches, model.texture.empty() ? nullptr : &model.texture, std::move(fit_options)),
      detector_(std::move(detector_options)) {}

ImageAlignment ImageAligner::align(const cv::Mat& gray) {
  const auto detections = detector_.detect(gray);
  if (detections.empty()) return {};
  return align_in_box(gray, detections.front());
}

ImageAlignment ImageAligner::align_in_box(const cv::Mat& gray, const FaceDetection& detection) const {
  ImageAlignment result;
  result.found = true;
  result.detection = detection;
  result.fit = fitter_.fit(gray, model_.initialiser.initial(detection));
  return result;
}

}  // namespace facetrack
