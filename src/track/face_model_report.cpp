// face_model_report(): the one description of a face model, for ft-train (with what training
// measured) and ft-inspect (from a file).

#include <cstdarg>
#include <cstdio>

#include "facetrack/track/face_model_training.hpp"

namespace facetrack {

namespace {

std::string vformat(const char* format, va_list arguments) {
  char buffer[1024];
  std::vsnprintf(buffer, sizeof buffer, format, arguments);
  return buffer;
}

// printf into a string.
__attribute__((format(printf, 1, 2))) std::string format(const char* format, ...) {
  va_list arguments;
  va_start(arguments, format);
  std::string text = vformat(format, arguments);
  va_end(arguments);
  return text;
}

// One line of the report: printf into a string, with the line end.
__attribute__((format(printf, 1, 2))) std::string line(const char* format, ...) {
  va_list arguments;
  va_start(arguments, format);
  std::string text = vformat(format, arguments);
  va_end(arguments);
  return text + "\n";
}

bool trained_here(const FaceModelTrainingSummary* training) {
  return training && training->options.base_model.empty();
}

std::string dataset_lines(const FaceModelTrainingSummary& training) {
  std::string text = line("training images: %d used, %zu skipped", training.images, training.skipped.size());
  for (const auto& problem : training.skipped)
    text += line("  skipped %s: %s", problem.name.c_str(), problem.reason.c_str());
  const Mirroring& mirroring = training.options.mirroring;
  const std::string offset =
      training.label_offset.measured()
          ? line("the labels %.2f px right of their content (measured on %d faces)", mirroring.label_x_offset,
                 training.label_offset.faces)
          : line("the labels %.2f px right of their content (%s)", mirroring.label_x_offset,
                 training.options.measure_label_x_offset ? "too few faces to measure it" : "as given");
  text += (mirroring.enabled ? "mirrored copies: " : "mirrored copies: none; ") + offset;
  return text;
}

std::string shape_line(const ShapeModel& shape, const FaceModelTrainingSummary* training) {
  if (shape.num_points() == 0) return line("shape model: none");
  return line("shape model: %d points, %d modes, %.1f%% of variance kept, %d training shapes%s", shape.num_points(),
              shape.num_modes(), 100.0 * shape.variance_fraction(), shape.training_shapes(),
              trained_here(training) && training->options.mirroring.enabled ? " (with mirrors)" : "");
}

std::string texture_line(const TextureModel& texture) {
  if (texture.empty()) return line("texture model: none");
  return line(
      "texture model: %d x %d frame, %d triangles, %d texture pixels, %d modes, %.1f%% of variance kept, %d "
      "images",
      texture.warp().frame_size().width, texture.warp().frame_size().height,
      static_cast<int>(texture.warp().triangles().size()), texture.num_pixels(), texture.num_modes(),
      100.0 * texture.variance_fraction(), texture.training_images());
}

// `what`: "texture regressor" or "fine texture regressor"; `trained` the training's summary of it
// (null when the model was not trained here).
std::string texture_regressor_line(const TextureRegressor& regressor, const char* what,
                                   const TextureRegressorSummary* trained) {
  if (regressor.empty()) return line("%s: none", what);
  const std::string features = to_string(regressor.feature_options());
  const TextureModel& frame = regressor.texture();
  if (trained && trained->training_fits > 0)
    return line("%s: %d training fits, on %s in a %d x %d frame; their NME %.2f%% -> %.2f%% with the correction", what,
                trained->training_fits, features.c_str(), frame.warp().frame_size().width,
                frame.warp().frame_size().height, 100.0 * trained->fitted_nme, 100.0 * trained->corrected_nme);
  return line("%s: %d x %d frame, %d pixels, %d features (%s), %d landmarks, %d training fits", what,
              frame.warp().frame_size().width, frame.warp().frame_size().height, regressor.num_pixels(),
              regressor.num_features(), features.c_str(), regressor.num_points(), regressor.training_fits());
}

// `what`: "patch experts" or "still-image patch experts".
std::string patch_line(const PatchExperts& patches, const char* what) {
  if (patches.empty()) return line("%s: none", what);
  std::string scales;
  for (int s = 0; s < patches.num_scales(); ++s) scales += format(" %g", patches.scale(s).frame.inter_ocular);
  const std::string kind =
      patches.hidden_units() > 0 ? format(", %d hidden units each", patches.hidden_units()) : std::string(", linear");
  return line("%s: %d landmarks x %d scales (IOD%s px), %d x %d patches, %d feature channel%s%s", what,
              patches.num_landmarks(), patches.num_scales(), scales.c_str(), patches.patch_size(), patches.patch_size(),
              patches.num_channels(), patches.num_channels() == 1 ? "" : "s", kind.c_str());
}

std::string profile_line(const ProfileViews& profiles, const FaceModelTrainingSummary* training) {
  if (training && !training->options.base_model.empty())
    return line("profile views: %s (from %s)", profiles.empty() ? "none" : "yes",
                training->options.base_model.string().c_str());
  if (training && training->profile_faces < 0) return line("profile views: not trained");
  const ProfileViewOptions* views = training ? &training->options.profile_views : nullptr;
  if (profiles.empty() && views)
    return line("profile views: none (%d faces turned beyond %g degrees, fewer than %d)", training->profile_faces,
                views->min_yaw_degrees, views->min_faces);
  if (profiles.empty()) return line("profile views: none");
  if (views)
    return line("profile views: yaw beyond +-%g degrees, %d faces per view (mirrored to each side)",
                views->min_yaw_degrees, training->profile_faces);
  return line("profile views: one each way, %d landmarks x %d scales", profiles.positive_yaw.num_landmarks(),
              profiles.positive_yaw.num_scales());
}

std::string start_line(const StartRegressor& regressor, const FaceModelTrainingSummary* training) {
  if (regressor.empty()) return line("start regressor: none");
  std::string text = format("start regressor: %d global and %d local stages, %d shape modes",
                            regressor.num_stages(StartRegressorStage::Kind::Global),
                            regressor.num_stages(StartRegressorStage::Kind::Local), regressor.shape_modes());
  if (training && !training->start_regressor.held_out_nme.empty()) {
    text += ", held-out start NME";
    for (double nme : training->start_regressor.held_out_nme) text += format(" %.2f%%", 100.0 * nme);
    text += format(" (%d training starts)", training->start_regressor.training_starts);
  }
  return text + "\n";
}

std::string refiner_line(const LandmarkRefiner& refiner, const FaceModelTrainingSummary* training) {
  if (refiner.empty()) return line("landmark refiner: none");
  std::string text =
      format("landmark refiner: %d levels, %d trees of depth %d, %d pixels per level, %d px crop", refiner.num_levels(),
             refiner.num_trees(), refiner.tree_depth(), refiner.features_per_level(), refiner.crop_size());
  if (training && training->landmark_refiner.training_fits > 0)
    text += format("; its %d training fits (%s) NME %.2f%% -> %.2f%% refined", training->landmark_refiner.training_fits,
                   training->options.landmark_refiner.cross_fit_folds > 1
                       ? format("cross-fitted in %d folds", training->options.landmark_refiner.cross_fit_folds).c_str()
                       : "by the model's own parts",
                   100.0 * training->landmark_refiner.fitted_nme, 100.0 * training->landmark_refiner.refined_nme);
  return text + "\n";
}

std::string response_map_line(const ResponseMapRegressor& regressor, const FaceModelTrainingSummary* training) {
  if (regressor.empty()) return line("response maps' regressor: none");
  std::string text = format("response maps' regressor: %d x %d maps of the %d landmarks at patch scale %d",
                            regressor.window(), regressor.window(), regressor.num_points(), regressor.scale() + 1);
  const ResponseMapRegressorSummary* trained = training ? &training->response_map_regressor : nullptr;
  if (trained && trained->training_fits > 0)
    text += format("; its %d training fits (%d left out) NME %.2f%% -> %.2f%% corrected", trained->training_fits,
                   trained->left_out, 100.0 * trained->nme_before, 100.0 * trained->nme_after);
  return text + "\n";
}

std::string detector_line(const FaceInitialiser& initialiser, const FaceModelTrainingSummary* training) {
  if (initialiser.empty()) return line("face detector: none");
  const bool taken = training && !training->options.initialiser_from.empty();
  return line("face detector: found %.1f%% of the training faces (%d frontal, %d profile boxes learned from)%s%s%s",
              100.0 * initialiser.training_detection_rate(), initialiser.frontal().samples,
              initialiser.profile().samples, taken ? " (from " : "",
              taken ? training->options.initialiser_from.string().c_str() : "", taken ? ")" : "");
}

std::string mean_head_line(const HeadPoseEstimator& head_pose, const FaceModelTrainingSummary* training) {
  if (head_pose.empty()) return line("mean 3D head: none (a head pose needs a 3D landmark file)");
  const bool known = training && !training->mean_head_source.empty();
  return line("mean 3D head: %d points, for the head pose and the profile views' yaw%s%s%s",
              static_cast<int>(head_pose.mean_head().rows()), known ? " (from " : "",
              known ? training->mean_head_source.string().c_str() : "", known ? ")" : "");
}

}  // namespace

std::string face_model_report(const FaceModel& model, const FaceModelTrainingSummary* training) {
  std::string text = training ? dataset_lines(*training) : std::string();
  text += shape_line(model.shape, training);
  text += texture_line(model.texture);
  text += texture_regressor_line(model.texture_regressor, "texture regressor",
                                 training ? &training->texture_regressor : nullptr);
  text += texture_regressor_line(model.fine_texture_regressor, "fine texture regressor",
                                 training ? &training->fine_texture_regressor : nullptr);
  text += patch_line(model.patches, "patch experts");
  text += patch_line(model.still_patches, "still-image patch experts");
  text += profile_line(model.profiles, training);
  text += start_line(model.start_regressor, training);
  text += response_map_line(model.response_map_regressor, training);
  text += refiner_line(model.refiner, training);
  text += detector_line(model.initialiser, training);
  text += mean_head_line(model.head_pose, training);
  return text;
}

}  // namespace facetrack
