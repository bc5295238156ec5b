#include "facetrack/track/face_model_training.hpp"

#include <cmath>
#include <cstdio>
#include <optional>

#include "facetrack/core/error.hpp"
#include "facetrack/core/landmarks.hpp"
#include "facetrack/track/image_aligner.hpp"

namespace facetrack {

namespace {

// A stage's progress as a (done, total) callback.
std::function<void(int, int)> stage_progress(const TrainingProgress& progress, const std::string& stage) {
  return [&progress, stage](int done, int total) {
    if (progress) progress(stage, done, total);
  };
}

// The options with every stage's mirroring set from the training's.
FaceModelTrainingOptions with_mirroring(FaceModelTrainingOptions options) {
  options.shape.mirroring = options.texture.mirroring = options.patches.mirroring =
      options.texture_regressor.mirroring = options.fine_texture_regressor.mirroring =
          options.start_regressor.mirroring = options.landmark_refiner.mirroring = options.mirroring;
  return options;
}

// The options the stages train with: with the labels' x offset measured on `dataset` when asked
// (also without mirrors: the model records it for mirroring its fits back), recorded in the
// summary.
FaceModelTrainingOptions with_label_offset(FaceModelTrainingOptions options, const Dataset& dataset,
                                           const TrainingProgress& progress, FaceModelTrainingSummary& summary) {
  if (options.measure_label_x_offset) {
    const auto label_progress = stage_progress(progress, "the labels' x offset");
    label_progress(0, 1);
    summary.label_offset = measure_label_x_offset(dataset.items);
    label_progress(1, 1);
    if (summary.label_offset.measured()) {
      options.mirroring.label_x_offset = summary.label_offset.x_offset;
      if (!summary.label_offset.inside_range)
        summary.warnings.push_back(
            "the labels' x offset is at the end of the range searched; the labels may lie "
            "further off their content");
    } else {
      summary.warnings.push_back("too few faces of 68 points to measure the labels' x offset; taken as " +
                                 std::to_string(options.mirroring.label_x_offset) + " px");
    }
  }
  return with_mirroring(std::move(options));
}

// The still-image experts' options: the tracker's with their own channels; nullopt for none.
std::optional<PatchTrainingOptions> still_patch_options(const FaceModelTrainingOptions& options) {
  if (options.still_patch_channels == 0) return {};
  if (options.still_patch_channels == options.patches.channels &&
      options.still_patch_hidden_units == options.patches.hidden_units)
    return {};  // the tracker's experts again
  PatchTrainingOptions still = options.patches;
  still.channels = options.still_patch_channels;
  still.hidden_units = options.still_patch_hidden_units;
  return still;
}

// Stages 1-3: the shape model, the texture model and the frontal patch experts (the tracker's
// and the still-image ones).
void train_frontal_models(const Dataset& dataset, const FaceModelTrainingOptions& options,
                          const TrainingProgress& progress, FaceModel& model) {
  const auto shape_progress = stage_progress(progress, "shape model");
  shape_progress(0, 1);
  std::vector<Shape2D> shapes;
  for (const auto& item : dataset.items) shapes.push_back(item.shape);
  model.shape = train_shape_model(shapes, options.shape);
  shape_progress(1, 1);

  model.texture = train_texture_model(dataset.items, model.shape, options.texture,
                                      stage_progress(progress, "texture model: sampling images"));
  model.patches = train_patch_experts(dataset.items, model.shape, options.patches, progress);
  if (const auto still = still_patch_options(options)) {
    const TrainingProgress still_progress = [&progress](const std::string& what, int done, int total) {
      if (progress) progress("still-image " + what, done, total);
    };
    model.still_patches = train_patch_experts(dataset.items, model.shape, *still, still_progress);
  }
}

bool has_mean_head_points(const Dataset& dataset) {
  return dataset.items.front().shape.rows() == ibug68::kNumPoints;
}

// Stage 4: the profile views on the faces the mean head finds turned.
void train_views(const Dataset& dataset, const FaceModelTrainingOptions& options, const HeadPoseEstimator& mean_head,
                 const TrainingProgress& progress, FaceModel& model, FaceModelTrainingSummary& summary) {
  if (!options.train_profile_views || mean_head.empty()) return;
  model.profiles =
      train_profile_views(dataset.items, model.shape, mean_head, options.patches, options.profile_views, progress);
  summary.profile_faces = model.profiles.training_faces;
}

// Stage 5: the texture regressor, from the CLM's fits with the model's still-image patch experts
// (it serves the still-image fit; the tracker takes the project-out step). A base model's
// regressor is replaced too: it belongs to the fits of the patch experts.
void train_regressor(const Dataset& dataset, const FaceModelTrainingOptions& options, const TrainingProgress& progress,
                     FaceModel& model, FaceModelTrainingSummary& summary) {
  model.texture_regressor = {};
  if (!options.train_texture_regressor) return;
  if (dataset.items.size() < static_cast<std::size_t>(kTextureRegressorMinFaces)) {
    summary.warnings.push_back(std::to_string(dataset.items.size()) + " training faces, fewer than the " +
                               std::to_string(kTextureRegressorMinFaces) +
                               " a texture regressor needs, so none is trained");
    return;
  }
  model.texture_regressor = train_texture_regressor(
      dataset.items, model.shape, model.still_image_patches(), options.texture_regressor, &summary.texture_regressor,
      stage_progress(progress, "texture regressor: CLM fits of the training faces"));
}

// Stage 5b: the fine texture regressor, from the fits that end in the texture regressor's step.
void train_fine_regressor(const Dataset& dataset, const FaceModelTrainingOptions& options,
                          const TrainingProgress& progress, FaceModel& model, FaceModelTrainingSummary& summary) {
  model.fine_texture_regressor = {};
  if (!options.train_fine_texture_regressor || model.texture_regressor.empty()) return;
  model.fine_texture_regressor = train_texture_regressor(
      dataset.items, model.shape, model.still_image_patches(), options.fine_texture_regressor,
      &summary.fine_texture_regressor,
      stage_progress(progress, "fine texture regressor: clm+aam fits of the training faces"), &model.texture_regressor);
}

bool same_matrix(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() && a == b;
}

// Stage 6 (and 7) from another model: its initialiser, and its start regressor when it predicts
// the parameters of this shape model (the placement depends on the detector and the data alone).
// Whether the initialiser's source can give the model its start regressor too: it has one for
// the same shape model (the start regressor predicts that model's parameters), or none is wanted.
bool start_regressor_copyable(const FaceModel& source, const FaceModelTrainingOptions& options,
                              const FaceModel& model) {
  if (!options.train_start_regressor || source.start_regressor.empty()) return true;
  return same_matrix(source.shape.mean(), model.shape.mean()) && same_matrix(source.shape.basis(), model.shape.basis());
}

void take_initialiser(const FaceModel& source, const FaceModelTrainingOptions& options, FaceModel& model) {
  model.initialiser = source.initialiser;
  if (options.train_start_regressor) model.start_regressor = source.start_regressor;
}

// Stages 6 and 7: the detector over the training images, its box placements, and the start
// regressor from the starts of the faces it found.
void train_initialisation(const Dataset& dataset, const FaceModelTrainingOptions& options,
                          const TrainingProgress& progress, FaceModel& model, FaceModelTrainingSummary& summary) {
  std::vector<std::optional<FaceDetection>> detections;
  model.initialiser =
      train_face_initialiser(dataset.items, model.shape, options.detector,
                             stage_progress(progress, "face detector on the training images"), &detections);
  if (!options.train_start_regressor) return;
  std::vector<StartTrainingFace> faces;
  for (std::size_t i = 0; i < dataset.items.size(); ++i)
    if (detections[i]) faces.push_back({&dataset.items[i], model.initialiser.initial(*detections[i])});
  if (faces.size() < static_cast<std::size_t>(kStartRegressorMinFaces)) {
    summary.warnings.push_back("the detector found " + std::to_string(faces.size()) +
                               " training faces, fewer than the " + std::to_string(kStartRegressorMinFaces) +
                               " a start regressor needs, so none is trained");
    return;
  }
  model.start_regressor = train_start_regressor(faces, model.shape, options.start_regressor, &summary.start_regressor,
                                                stage_progress(progress, "start regressor stages"));
}

// Stage 8's training rows: the still-image pipeline's own fit of every training face and of its
// mirror (as ImageAligner fits a photo, from the detector's box, before the mirrored average:
// where the regressor is applied), each with its features and the offsets to the truth. A face
// the detector misses gives no row.
std::vector<ResponseMapTrainingRow> response_map_rows(const Dataset& dataset, const FaceModelTrainingOptions& options,
                                                      const FaceModel& model, int scale,
                                                      const std::function<void(int, int)>& progress) {
  const int mirrors = options.mirroring.enabled ? 2 : 1;
  const int count = static_cast<int>(dataset.items.size()) * mirrors;
  std::vector<std::optional<ResponseMapTrainingRow>> rows(static_cast<std::size_t>(count));
  MirroredFitOptions own_fit_only;
  own_fit_only.enabled = false;
  RefinementOptions no_refiner;
  no_refiner.enabled = false;
  int done = 0;
  progress(0, count);
  ImageAligner(model, FitOptions{}, options.detector);  // a bad detector setup fails here, not in a thread
#pragma omp parallel
  {
    // One aligner per thread (its detector keeps scratch buffers).
    ImageAligner aligner(model, FitOptions{}, options.detector, ProfileRefitOptions{}, no_refiner, own_fit_only);
#pragma omp for schedule(dynamic)
    for (int k = 0; k < count; ++k) {
      const LabelledImage& item = dataset.items[static_cast<std::size_t>(k / mirrors)];
      cv::Mat gray = item.image;
      Shape2D truth = item.shape;
      if (k % mirrors == 1) std::tie(gray, truth) = mirror(gray, truth, options.mirroring.label_x_offset);
      const ImageAlignment alignment = aligner.align(gray);
      if (alignment.found)
        rows[static_cast<std::size_t>(k)] =
            response_map_training_row(gray, alignment.fit.shape, truth, model.still_image_patches(), model.shape, scale,
                                      options.response_map_regressor.window);
#pragma omp critical
      progress(++done, count);
    }
  }
  std::vector<ResponseMapTrainingRow> found;
  for (auto& row : rows)
    if (row) found.push_back(std::move(*row));
  return found;
}

// Stage 8: the response maps' regressor, learned from the fits of the model's other parts.
void train_response_maps(const Dataset& dataset, const FaceModelTrainingOptions& options,
                         const TrainingProgress& progress, FaceModel& model, FaceModelTrainingSummary& summary) {
  model.response_map_regressor = {};
  if (!options.train_response_map_regressor) return;
  if (model.shape.num_points() != ibug68::kNumPoints) {
    summary.warnings.push_back("the response maps' regressor measures its fits by iBUG-68's eye corners, so a "
                               "model of " + std::to_string(model.shape.num_points()) + " landmarks has none");
    return;
  }
  const PatchExperts& experts = model.still_image_patches();
  const int scale = options.response_map_regressor.scale < 0 ? experts.num_scales() - 1
                                                              : options.response_map_regressor.scale;
  if (scale >= experts.num_scales())
    throw Error("face model training: the response maps' regressor's scale " + std::to_string(scale) +
                " is beyond the patch experts' " + std::to_string(experts.num_scales()) + " scales");
  const std::vector<ResponseMapTrainingRow> rows = response_map_rows(
      dataset, options, model, scale, stage_progress(progress, "response maps' regressor: fits of the training faces"));
  if (rows.empty()) {
    summary.warnings.push_back("the detector found none of the training faces, so no response maps' regressor");
    return;
  }
  model.response_map_regressor =
      train_response_map_regressor(rows, scale, options.response_map_regressor, &summary.response_map_regressor);
}

// The refiner's training fits of the faces of each fold, made by the frontal parts and texture
// regressor trained on the other folds (stages 1-3 and 5 again, without the mirrored copies'
// warnings), so that they err as fits of unseen faces do.
std::vector<RefinerTrainingFace> cross_fitted_faces(const Dataset& dataset, const FaceModelTrainingOptions& options,
                                                    const TrainingProgress& progress) {
  const int folds = options.landmark_refiner.cross_fit_folds;
  const std::vector<int> fold_of = cross_fit_fold_of(dataset.items, folds);
  std::vector<RefinerTrainingFace> faces;
  for (int fold = 0; fold < folds; ++fold) {
    Dataset rest, held_out;
    for (std::size_t i = 0; i < dataset.items.size(); ++i)
      (fold_of[i] == fold ? held_out : rest).items.push_back(dataset.items[i]);
    if (held_out.items.empty() || rest.items.empty()) continue;
    const std::string stage = "landmark refiner: fold " + std::to_string(fold + 1) + "/" + std::to_string(folds);
    const TrainingProgress fold_progress = [&progress, &stage](const std::string& what, int done, int total) {
      if (progress) progress(stage + ", " + what, done, total);
    };
    FaceModel parts;
    FaceModelTrainingSummary ignored;
    train_frontal_models(rest, options, fold_progress, parts);
    train_regressor(rest, options, fold_progress, parts, ignored);
    train_fine_regressor(rest, options, fold_progress, parts, ignored);
    for (RefinerTrainingFace& face : refiner_training_fits(held_out.items, parts, options.landmark_refiner,
                                                           stage_progress(fold_progress, "fits of the held-out faces")))
      faces.push_back(std::move(face));
  }
  return faces;
}

// Stage 8: the landmark refiner, from still-image fits of the training faces: cross-fitted
// (each fold by parts trained on the others), or with the model's own parts.
void train_refiner(const Dataset& dataset, const FaceModelTrainingOptions& options, const TrainingProgress& progress,
                   FaceModel& model, FaceModelTrainingSummary& summary) {
  model.refiner = {};
  if (!options.train_landmark_refiner) return;
  if (dataset.items.size() < static_cast<std::size_t>(kLandmarkRefinerMinFaces)) {
    summary.warnings.push_back(std::to_string(dataset.items.size()) + " training faces, fewer than the " +
                               std::to_string(kLandmarkRefinerMinFaces) +
                               " a landmark refiner needs, so none is trained");
    return;
  }
  const std::vector<RefinerTrainingFace> faces =
      options.landmark_refiner.cross_fit_folds > 1
          ? cross_fitted_faces(dataset, options, progress)
          : refiner_training_fits(dataset.items, model, options.landmark_refiner,
                                  stage_progress(progress, "landmark refiner: fits of the faces"));
  model.refiner = train_landmark_refiner(faces, model.shape, options.landmark_refiner, &summary.landmark_refiner,
                                         stage_progress(progress, "landmark refiner: levels of trees"));
}

}  // namespace

void FaceModelTrainingOptions::validate() const {
  shape.validate();
  texture.validate();
  patches.validate();
  if (!(still_patch_channels == 0 || valid_patch_channels(still_patch_channels)))
    throw Error("face model training: still_patch_channels must be 0 (none), 1, 2, 4, 5 or 6");
  if (still_patch_hidden_units < 0 || still_patch_hidden_units > kMaxNeurons)
    throw Error("face model training: still_patch_hidden_units must be in [0, " + std::to_string(kMaxNeurons) + "]");
  profile_views.validate();
  texture_regressor.validate();
  fine_texture_regressor.validate();
  response_map_regressor.validate();
  // (With a base model its experts' scales count; the stage checks those.)
  if (base_model.empty() && response_map_regressor.scale >= static_cast<int>(patches.scales.size()))
    throw Error("face model training: the response maps' regressor's scale must be below the " +
                std::to_string(patches.scales.size()) + " patch scales (or -1, the finest)");
  detector.validate();
  start_regressor.validate();
  landmark_refiner.validate();
  if (!(std::abs(mirroring.label_x_offset) <= 10.0))
    throw Error("face model training: the labels' x offset must be within 10 pixels of 0");
}

std::string FaceModelTraining::report() const {
  return face_model_report(model, &summary);
}

FaceModelTrainer::FaceModelTrainer(FaceModelTrainingOptions options) : options_(std::move(options)) {
  options_.validate();
  if (!options_.base_model.empty()) base_model_ = FaceModel::load(options_.base_model);
  const int map_scale = options_.response_map_regressor.scale;
  if (base_model_ && options_.train_response_map_regressor &&
      map_scale >= base_model_->still_image_patches().num_scales())
    throw Error(options_.base_model.string() + ": its patch experts have no scale " + std::to_string(map_scale) +
                " for the response maps' regressor");
  if (!options_.initialiser_from.empty()) initialiser_source_ = FaceModel::load(options_.initialiser_from);
  // A cascade that does not load fails here (the detector runs over the training images for the
  // initialiser, and for the response maps' regressor's fits).
  if (options_.initialiser_from.empty() || options_.train_response_map_regressor) {
    const FaceDetector check(options_.detector);
  }
  if (!options_.mean_head.empty()) mean_head_ = HeadPoseEstimator::load_landmarks_3d(options_.mean_head);
}

FaceModelTraining FaceModelTrainer::train(const Dataset& dataset, const TrainingProgress& progress) const {
  if (dataset.items.empty()) throw Error("face model training: no training images");
  FaceModelTraining result;
  FaceModel& model = result.model;
  FaceModelTrainingSummary& summary = result.summary;
  const FaceModelTrainingOptions options = with_label_offset(options_, dataset, progress, summary);
  summary.options = options;
  summary.images = static_cast<int>(dataset.items.size());
  summary.skipped = dataset.problems;

  // The mean head needs the 68 iBUG points; another markup trains without it.
  HeadPoseEstimator mean_head = mean_head_;
  if (!mean_head.empty() && !has_mean_head_points(dataset)) {
    summary.warnings.push_back("the training shapes have " + std::to_string(dataset.items.front().shape.rows()) +
                               " points, not the mean 3D head's 68, so no profile views and no mean head");
    mean_head = {};
  }
  if (base_model_) {
    model = *base_model_;
    model.start_regressor = {};
    if (!mean_head.empty()) model.head_pose = mean_head;
    summary.mean_head_source = mean_head.empty() ? options.base_model : options.mean_head;
  } else {
    train_frontal_models(dataset, options, progress, model);
    train_views(dataset, options, mean_head, progress, model, summary);
    model.head_pose = mean_head;
    summary.mean_head_source = options.mean_head;
  }
  if (model.head_pose.empty()) {
    summary.mean_head_source.clear();
    const bool views_lost = !base_model_ && options.train_profile_views;
    summary.warnings.push_back(std::string("no mean 3D head, so the model has ") +
                               (views_lost ? "no profile views and " : "") +
                               "no head pose of its own (a tracker then needs a 3D landmark file)");
  }
  train_regressor(dataset, options, progress, model, summary);
  train_fine_regressor(dataset, options, progress, model, summary);
  // A start regressor of another shape model cannot be copied, and training one needs the
  // detector's boxes of the training faces, which the source does not keep: run the detector.
  if (initialiser_source_ && start_regressor_copyable(*initialiser_source_, options, model)) {
    take_initialiser(*initialiser_source_, options, model);
  } else {
    if (initialiser_source_)
      summary.warnings.push_back(options.initialiser_from.string() +
                                 "'s start regressor belongs to another shape model, so the detector was run over "
                                 "the training images to train the initialiser and a start regressor afresh");
    train_initialisation(dataset, options, progress, model, summary);
  }
  model.label_x_offset = options.mirroring.label_x_offset;
  train_response_maps(dataset, options, progress, model, summary);
  train_refiner(dataset, options, progress, model, summary);
  return result;
}

FaceModelTraining train_face_model(const Dataset& dataset, const FaceModelTrainingOptions& options,
                                   const TrainingProgress& progress) {
  return FaceModelTrainer(options).train(dataset, progress);
}

}  // namespace facetrack
