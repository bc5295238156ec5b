#pragma once
// Everything ft-train learns, in one file: the shape model, the texture model and its regressor,
// the patch experts and profile views, the detector-box initialiser, the start regressor, the
// response maps' regressor, the landmark refiner and the mean 3D head of the head pose
// (docs/model-format.md lists the sections).

#include <filesystem>

#include "facetrack/fit/response_map_regressor.hpp"
#include "facetrack/models/shape_model.hpp"
#include "facetrack/models/texture_model.hpp"
#include "facetrack/models/texture_regressor.hpp"
#include "facetrack/patches/patch_experts.hpp"
#include "facetrack/track/face_initialiser.hpp"
#include "facetrack/track/head_pose.hpp"
#include "facetrack/track/landmark_refiner.hpp"
#include "facetrack/track/profile_views.hpp"
#include "facetrack/track/start_regressor.hpp"

namespace facetrack {

class ModelFile;

struct FaceModel {
  ShapeModel shape;
  TextureModel texture;  // may be empty in models trained without it
  // What the texture says about the landmarks (sections TXRF and TXRG, with its own texture
  // frame): may be empty.
  TextureRegressor texture_regressor;
  // A second learned texture step (sections TXF2 and TXR2): trained on the fits that the first
  // step ends in, it reads the texture in a frame as fine as the finest patch experts' and takes
  // a last level of the still-image fit from there (ImageAligner, the tracker's fit after a
  // detection; docs/results.md, "A second, finer texture step"). May be empty (older models, or
  // ft-train --no-fine-texture-regressor).
  TextureRegressor fine_texture_regressor;
  static constexpr TextureRegressorTags kFineTextureRegressorTags{make_tag("TXR2"), make_tag("TXF2")};
  // The patch experts of the tracker's fits (section PTCH), and of still images when the model
  // has no still-image experts.
  PatchExperts patches;
  // Patch experts for still-image fits (section PTST: ImageAligner, and the tracker's fit after a
  // detection, which starts from a box as a still image's does): the same landmarks and scales
  // with more feature channels (gradient orientations), which fit unseen photos better but cost
  // twice as much per response map and make the tracker less steady (docs/results.md, "The
  // patch experts: augmented training faces and orientation channels"). May be empty (older
  // models, or ft-train --still-patch-channels 0).
  PatchExperts still_patches;
  static constexpr SectionTag kStillPatchesTag = make_tag("PTST");
  FaceInitialiser initialiser;
  ProfileViews profiles;           // may be empty (sections PTVP and PTVN, both or neither)
  StartRegressor start_regressor;  // may be empty (section SREG): the box placement alone
  // The last correction of a fit from a detection, from the still-image experts' response maps
  // around it (section RMRG): after the fine texture step of the photo's fit and of the mirrored
  // photo's, before they are averaged, and after the tracker's fit after a detection. May be
  // empty (older models, or ft-train --no-response-map-regressor).
  ResponseMapRegressor response_map_regressor;
  // The regression trees that refine still-image fits (section LREF; the tracker's only when
  // TrackerOptions::refinement asks): may be empty (older models, or trained without it), and
  // the fit's landmarks are then the result.
  LandmarkRefiner refiner;
  // The mean 3D head that gives a fit its head pose, and so the profile views their yaw (section
  // HEAD): empty in models trained before it, which then need a 3D landmark file for a pose.
  HeadPoseEstimator head_pose;
  // Pixels right of their content the training photos were labelled (Mirroring,
  // facetrack/core/landmarks.hpp), so the model's landmarks lie that far right of what they mark
  // too: a fit of a flipped photo is mirrored back with it (ImageAligner's mirrored fit). Section
  // LABL; 0 in models trained before it, whose mirrored copies were made at 0 and whose fits
  // therefore lie on the content (a training without mirrors learns the labels' own offset,
  // which ft-train measures all the same).
  double label_x_offset = 0.0;
  static constexpr SectionTag kLabelOffsetTag = make_tag("LABL");

  // The patch experts of a fit from a detection (ImageAligner, the tracker's fit after a
  // detection, and the fits the texture regressor and the landmark refiner learn from):
  // still_patches when the model has them, else patches.
  const PatchExperts& still_image_patches() const { return still_patches.empty() ? patches : still_patches; }

  // The texture model and regressor as a Fitter takes them: null when the model has none.
  const TextureModel* texture_or_null() const { return texture.empty() ? nullptr : &texture; }
  const TextureRegressor* texture_regressor_or_null() const {
    return texture_regressor.empty() ? nullptr : &texture_regressor;
  }
  const TextureRegressor* fine_texture_regressor_or_null() const {
    return fine_texture_regressor.empty() ? nullptr : &fine_texture_regressor;
  }

  // Reads and checks every section; throws Error naming the file and what is wrong (not a
  // model, a model without patch experts, newer or corrupt sections, parts that disagree).
  static FaceModel load(const std::filesystem::path& path);
  // The same from a loaded file (its source() names it in the messages).
  static FaceModel read(const ModelFile& file);
  // Written to a temporary name and renamed.
  void save(const std::filesystem::path& path) const;
};

// Where the fitter starts for a detected face: the box placement, moved by the start regressor
// when the model has one. `gray` is the 8-bit grey image the face was detected in.
ShapeParameters initial_estimate(const FaceModel& model, const cv::Mat& gray, const FaceDetection& detection);

// The head pose of `model`'s fits: the mean 3D head of the 3D landmark file `landmarks_3d` when
// one is given (HeadPoseEstimator::load_landmarks_3d, which throws Error for a bad file), else
// the model's own (empty when the model has none).
HeadPoseEstimator head_pose_estimator(const FaceModel& model, const std::filesystem::path& landmarks_3d = {});

// The shipped model: $FACETRACK_MODEL if set, else share/facetrack/models/face68.ftm beside the
// running executable's install prefix, else models/face68.ftm in the source tree. Throws Error
// listing the places looked at when none exists.
std::filesystem::path default_model_path();
// The shipped animation prior (models/animation-prior.ftm, made by ft-train-prior), found the
// same way; $FACETRACK_PRIOR overrides it.
std::filesystem::path default_animation_prior_path();

}  // namespace facetrack
