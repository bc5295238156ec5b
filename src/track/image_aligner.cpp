#include "facetrack/track/image_aligner.hpp"

#include <chrono>
#include <opencv2/core.hpp>

#include "facetrack/core/error.hpp"
#include "facetrack/core/landmarks.hpp"

namespace facetrack {

void ProfileRefitOptions::validate() const {
  if (!(min_yaw_degrees > 0.0 && min_yaw_degrees < 90.0))
    throw Error("image aligner: the profile refit's min_yaw_degrees must be in (0, 90)");
}

void MirroredFitOptions::validate() const {
  if (!(max_disagreement > 0.0)) throw Error("image aligner: the mirrored fit's max_disagreement must be > 0");
}

namespace {

// The detection of the same face in the image flipped left to right.
FaceDetection mirrored_detection(const FaceDetection& detection, int image_width) {
  FaceDetection mirrored = detection;
  mirrored.box.x = image_width - detection.box.x - detection.box.width;
  mirrored.rotation = -detection.rotation;
  if (detection.view == FaceDetection::View::LeftProfile) mirrored.view = FaceDetection::View::RightProfile;
  if (detection.view == FaceDetection::View::RightProfile) mirrored.view = FaceDetection::View::LeftProfile;
  return mirrored;
}

}  // namespace

ImageAligner::ImageAligner(const FaceModel& model, FitOptions fit_options, FaceDetectorOptions detector_options,
                           ProfileRefitOptions profile_refit, RefinementOptions refinement,
                           MirroredFitOptions mirrored_fit, FineTextureStepOptions fine_texture_step,
                           ResponseMapStepOptions response_map_step)
    : model_(model),
      fitter_(model.shape, model.still_image_patches(), model.texture_or_null(), model.texture_regressor_or_null(),
              fit_options),
      fine_texture_step_(model.shape, model.still_image_patches(), model.fine_texture_regressor_or_null(), fit_options,
                         fine_texture_step),
      detector_(std::move(detector_options)),
      profile_refit_(std::move(profile_refit)),
      mirrored_fit_(mirrored_fit) {
  profile_refit_.validate();
  mirrored_fit_.validate();
  if (model.shape.num_points() != ibug68::kNumPoints) mirrored_fit_.enabled = false;
  if (refinement.enabled && !model.refiner.empty()) refiner_ = &model.refiner;
  if (response_map_step.enabled && !model.response_map_regressor.empty())
    response_map_regressor_ = &model.response_map_regressor;
  if (profile_refit_.head_pose.empty()) profile_refit_.head_pose = model.head_pose;
  if (profile_refit_.enabled && !profile_refit_.head_pose.empty() && !model.profiles.empty()) {
    const TextureModel* texture = model.texture_or_null();
    const TextureRegressor* regressor = model.texture_regressor_or_null();
    positive_yaw_fitter_ =
        std::make_unique<Fitter>(model.shape, model.profiles.positive_yaw, texture, regressor, fit_options);
    negative_yaw_fitter_ =
        std::make_unique<Fitter>(model.shape, model.profiles.negative_yaw, texture, regressor, fit_options);
  }
}

ImageAlignment ImageAligner::align(const cv::Mat& gray) {
  int boxes_fitted = 0;
  double fit_seconds = 0.0;
  const auto timed = [&fit_seconds](const auto& step) {
    const auto start = std::chrono::steady_clock::now();
    step();
    fit_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  const auto fit_box = [&](const FaceDetection& detection) {
    ImageAlignment alignment;
    timed([&] { alignment = fit_in_box(gray, detection); });
    ++boxes_fitted;
    return alignment;
  };
  // The box is chosen by its fit's own confidence; the fit is finished only then.
  std::optional<ImageAlignment> alignment =
      fit_detected_face(detector_, gray, fit_box, [](const ImageAlignment& a) { return a.fit.confidence; });
  ImageAlignment result = alignment ? std::move(*alignment) : ImageAlignment{};
  if (result.found) timed([&] { finish_fit(gray, result); });
  if (result.found && mirrored_fit_.enabled) timed([&] { add_mirrored_fit(gray, result); });
  result.boxes_fitted = boxes_fitted;
  result.fit_seconds = fit_seconds;
  return result;
}

void ImageAligner::add_mirrored_fit(const cv::Mat& gray, ImageAlignment& alignment) const {
  cv::Mat flipped;
  cv::flip(gray, flipped, 1);
  const ImageAlignment mirrored = align_in_box(flipped, mirrored_detection(alignment.detection, gray.cols));
  alignment.mirrored_fit_shape = mirror_shape(mirrored.fit.shape, gray.cols, model_.label_x_offset);
  const Shape2D& own = alignment.fit.shape;
  const double disagreement = (alignment.mirrored_fit_shape - own).rowwise().norm().mean();
  if (disagreement > mirrored_fit_.max_disagreement * ibug68::inter_ocular_distance(own)) return;
  alignment.fit.shape = 0.5 * (own + alignment.mirrored_fit_shape);
  alignment.mirrored_fit_averaged = true;
}

ImageAlignment ImageAligner::align_in_box(const cv::Mat& gray, const FaceDetection& detection) const {
  ImageAlignment result = fit_in_box(gray, detection);
  finish_fit(gray, result);
  return result;
}

ImageAlignment ImageAligner::fit_in_box(const cv::Mat& gray, const FaceDetection& detection) const {
  ImageAlignment result;
  result.found = true;
  result.detection = detection;
  result.fit = fitter_.fit(gray, initial_estimate(model_, gray, detection));
  if (positive_yaw_fitter_) {
    const double yaw = profile_refit_.head_pose.estimate(result.fit.shape).rotation.y();
    ViewedFit viewed = refit_turned_head(gray, std::move(result.fit), yaw, profile_refit_.min_yaw_degrees,
                                         *positive_yaw_fitter_, *negative_yaw_fitter_);
    result.fit = std::move(viewed.fit);
    result.view = viewed.view;
  }
  result.fitted_shape = result.fit.shape;
  return result;
}

void ImageAligner::finish_fit(const cv::Mat& gray, ImageAlignment& alignment) const {
  alignment.fit = fine_texture_step_.apply(gray, alignment.fit);
  const bool failed = alignment.fit.failed();
  if (response_map_regressor_ && !failed)
    alignment.fit.shape =
        response_map_regressor_->correct(gray, alignment.fit.shape, model_.still_image_patches(), model_.shape);
  alignment.fitted_shape = alignment.fit.shape;
  if (refiner_ && !failed) {
    alignment.fit.shape = refiner_->refine(gray, alignment.fit.shape);
    alignment.refined = true;
  }
}

}  // namespace facetrack
