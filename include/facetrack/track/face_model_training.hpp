#pragma once
// Training a whole face model, as ft-train does: the order of the stages, what may be taken
// from an earlier model, what is left out when there are too few faces, and the summary that
// ft-train prints (and ft-inspect prints again from a model file).
//
// The stages, in their order (each section of docs/model-format.md):
//   1. the shape model (SHAP) from the labelled shapes;
//   2. the texture model (TEXR) and 3. the patch experts (PTCH) from the images and that model,
//      and again with more feature channels for still images (PTST);
//   4. the profile views (PTVP, PTVN) on the faces the mean 3D head finds turned;
//   5. the texture regressor (TXRF, TXRG) from the CLM's fits with the still-image experts;
//   6. the detector-box initialiser (INIT) from the detector run over the images;
//   7. the start regressor (SREG) from the detector's starts;
//   8. the response maps' regressor (RMRG) from the still-image pipeline's fits of the training
//      faces and their mirrors (each found by the detector and fitted as ImageAligner fits it);
//   9. the landmark refiner (LREF) from the still-image fits of the training faces.
// The mean 3D head itself is stored too (HEAD), so that the model gives a head pose anywhere.
// The labels' x offset for the mirrored copies is measured first (Mirroring). With a base model,
// stages 1-4 (and its mean head) are taken from it; with an initialiser source, stages 6 and 7
// are when the two shape models are the same (else both are trained). Stages 8 and 9 (the latter
// when asked for) are always trained afresh (they learn the fits of the model's own parts).

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "facetrack/core/dataset.hpp"
#include "facetrack/core/label_offset.hpp"
#include "facetrack/core/landmarks.hpp"
#include "facetrack/fit/response_map_regressor_training.hpp"
#include "facetrack/fit/texture_regressor_training.hpp"
#include "facetrack/models/shape_model_training.hpp"
#include "facetrack/models/texture_model_training.hpp"
#include "facetrack/patches/patch_expert_training.hpp"
#include "facetrack/track/face_detector.hpp"
#include "facetrack/track/face_model.hpp"
#include "facetrack/track/landmark_refiner_training.hpp"
#include "facetrack/track/profile_views.hpp"
#include "facetrack/track/start_regressor.hpp"

namespace facetrack {

struct FaceModelTrainingOptions {
  // Each stage's options. Their mirroring is set from `mirroring` below; the patch
  // experts' seed is the seed of the training's random choices (negatives, held-out images).
  ShapeModelTrainingOptions shape;
  TextureModelTrainingOptions texture;
  PatchTrainingOptions patches;
  ProfileViewOptions profile_views;
  TextureRegressorTrainingOptions texture_regressor;
  // The fine texture regressor (FaceModel::fine_texture_regressor): trained as the texture
  // regressor but on the fits that the texture regressor's own step ends in, and reading the face
  // in a frame of the finest patch experts' inter-ocular distance, its gradient histograms over
  // cells of 6 px (4 px measured the same with a third more features).
  TextureRegressorTrainingOptions fine_texture_regressor = [] {
    TextureRegressorTrainingOptions o;
    o.texture.frame_inter_ocular = 50.0;
    o.features.cell_size = 6;
    return o;
  }();
  FaceDetectorOptions detector;
  StartRegressorOptions start_regressor;
  ResponseMapRegressorTrainingOptions response_map_regressor;
  LandmarkRefinerTrainingOptions landmark_refiner;

  // The still-image patch experts (FaceModel::still_patches): the patch experts trained again
  // with this many feature channels (patches' other options), for the still-image fit and the
  // tracker's fits after a detection. 6 (grey, gradient magnitude, 4 orientation bins): on the
  // dev split 3.92% -> 3.81% mean NME (the fit-split model), while the tracker's frame-to-frame
  // fits keep the two-channel experts, twice as fast and steadier on video (docs/results.md).
  // 0, or patches.channels without hidden units: none, still images use the tracker's experts.
  int still_patch_channels = 6;
  // The still-image experts' hidden units (PatchTrainingOptions::hidden_units): nonlinear experts
  // for still images and the tracker's fits after a detection (trained also with the tracker's
  // channel count; still_patch_channels 0 still means none). 8: the fit-split model's dev split
  // 3.81% -> 3.78% mean NME, moving dev photos 94.47% -> 95.68% of frames within 8% (fewer
  // detections whose fit is refused), 10% more time per photo (docs/results.md). 0: linear SVMs.
  int still_patch_hidden_units = 8;

  // The stages that may be left out: without the profile views the fitter has the frontal patch
  // experts only; without the texture regressor clm+aam takes the paper's project-out step;
  // without the start regressor the fit starts from the box placement alone.
  bool train_profile_views = true;
  bool train_texture_regressor = true;
  // The fine texture regressor needs the texture regressor (it learns what that one's fits miss).
  bool train_fine_texture_regressor = true;
  bool train_start_regressor = true;
  // The response maps' regressor (FaceModel::response_map_regressor): the fit-split model's dev
  // split 3.20% -> 3.15% mean NME for one more set of response maps per fit (docs/results.md).
  bool train_response_map_regressor = true;
  // The landmark refiner is trained only on request (ft-train --landmark-refiner): without it
  // the fit's landmarks are the result. docs/results.md, "Refinement after the fit", says why.
  bool train_landmark_refiner = false;
  // Add the mirror image of every training face, in every stage that takes them, and how far
  // right of their content the faces are labelled (Mirroring, facetrack/core/landmarks.hpp).
  Mirroring mirroring;
  // Measure mirroring.label_x_offset on the training faces first (measure_label_x_offset) and
  // mirror with that instead: 300-W's photos in ../shared are labelled about 1 px right of their
  // content, which mirrored copies at offset 0 turned into a 1 px error on every photo (the
  // fit-split model retrained with the offset: dev NME 3.53% -> 3.43%; docs/results.md). The
  // offset is measured also without mirroring, and kept in the model (FaceModel::
  // label_x_offset). False: use mirroring.label_x_offset as given.
  bool measure_label_x_offset = true;

  // A 3D landmark file of a mean head (read_landmarks_3d; the ICT avatar's
  // ibug68_mean_neutral.txt): the training faces' yaw for the profile views, and the model's
  // mean head (HEAD). Empty: none, so no profile views, and no HEAD unless the base model has one.
  std::filesystem::path mean_head;
  // A face model to take the shape and texture models, the patch experts, the profile views and
  // (when mean_head is empty) the mean head from: only the texture regressor, the initialiser and
  // the start regressor are trained (for another detector, to try their options, or to add a
  // texture regressor to an older model). Empty: train everything.
  std::filesystem::path base_model;
  // A face model to take the detector-box initialiser from instead of running the detector over
  // the training images again (it depends only on the detector and the data), and its start
  // regressor when its shape model is the new one's (the start regressor predicts that shape
  // model's parameters). When it is not, the detector is run after all (a start regressor is
  // trained on its boxes), with a warning. Empty: run the detector.
  std::filesystem::path initialiser_from;

  void validate() const;  // throws Error
};

// What a training run did, besides the model: what ft-train reports.
struct FaceModelTrainingSummary {
  FaceModelTrainingOptions options;  // as used (every stage's mirroring set, the measured offset in)
  // The labels' x offset as measured on the training faces (faces 0 when not measured: not
  // asked, no mirroring, or too few faces of 68 points).
  LabelOffsetEstimate label_offset;
  int images = 0;                       // training images
  std::vector<DatasetProblem> skipped;  // images the dataset left out (DatasetOptions::skip_bad)
  // Profile views: the faces per view found turned beyond options.profile_views.min_yaw_degrees
  // (also when too few to train them); -1 when not attempted or taken from the base model.
  int profile_faces = -1;
  TextureRegressorSummary texture_regressor;       // training_fits 0 when none was trained
  TextureRegressorSummary fine_texture_regressor;  // the same
  StartRegressorSummary start_regressor;           // held_out_nme empty when none was trained
  ResponseMapRegressorSummary response_map_regressor;  // training_fits 0 when none was trained
  LandmarkRefinerSummary landmark_refiner;         // training_fits 0 when none was trained
  // Where the mean head came from: options.mean_head, options.base_model, or empty for none.
  std::filesystem::path mean_head_source;
  // What was left out and why (too few faces, a start regressor of another shape model, no mean
  // head), one sentence each.
  std::vector<std::string> warnings;
};

struct FaceModelTraining {
  FaceModel model;
  FaceModelTrainingSummary summary;
  // The summary ft-train prints: face_model_report(model, &summary).
  std::string report() const;
};

// `progress(stage, done, total)`: the stage's name and how far it is (optional).
using TrainingProgress = std::function<void(const std::string& stage, int done, int total)>;

class FaceModelTrainer {
 public:
  // Validates `options` and reads every file they name (the base model, the initialiser's
  // source, the mean head) and the detector's cascades: a bad one throws Error here, before any
  // image is loaded.
  explicit FaceModelTrainer(FaceModelTrainingOptions options);

  // Trains on `dataset` (images loaded, 8-bit grey; its problems go into the summary). Throws
  // Error for an empty dataset and for what a stage refuses (e.g. a detector that finds none of
  // the faces).
  FaceModelTraining train(const Dataset& dataset, const TrainingProgress& progress = {}) const;

 private:
  FaceModelTrainingOptions options_;
  std::optional<FaceModel> base_model_, initialiser_source_;
  HeadPoseEstimator mean_head_;  // from options_.mean_head; empty when none is given
};

// FaceModelTrainer(options).train(dataset, progress).
FaceModelTraining train_face_model(const Dataset& dataset, const FaceModelTrainingOptions& options,
                                   const TrainingProgress& progress = {});

// What a face model holds, one line per part (the model's own numbers: modes, frames, patch
// scales, profile views, start regressor stages, the detector's training rate, the mean head),
// with what its training measured when `training` is given. ft-train prints it after training
// and ft-inspect for a model file; parts a model lacks are "none".
std::string face_model_report(const FaceModel& model, const FaceModelTrainingSummary* training = nullptr);

}  // namespace facetrack
