#include "facetrack/track/face_model.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "facetrack/core/byte_io.hpp"
#include "facetrack/core/error.hpp"
#include "facetrack/core/model_file.hpp"

namespace fs = std::filesystem;

namespace facetrack {

namespace {
constexpr std::uint32_t kLabelOffsetVersion = 1;
constexpr double kMaxLabelOffset = 10.0;  // pixels; FaceModelTrainingOptions::validate's bound
}  // namespace

FaceModel FaceModel::load(const fs::path& path) {
  return read(ModelFile::load(path));
}

FaceModel FaceModel::read(const ModelFile& file) {
  const std::string path = file.source();
  FaceModel model;
  model.shape = ShapeModel::read(file);
  model.patches = PatchExperts::read(file);
  model.initialiser = FaceInitialiser::read(file);
  if (file.has(TextureModel::kSectionTag)) model.texture = TextureModel::read(file);
  if (file.has(ProfileViews::kPositiveYawTag) != file.has(ProfileViews::kNegativeYawTag))
    throw Error(path + ": corrupt model (only one of the two profile views)");
  if (file.has(ProfileViews::kPositiveYawTag)) {
    model.profiles.positive_yaw = PatchExperts::read(file, ProfileViews::kPositiveYawTag);
    model.profiles.negative_yaw = PatchExperts::read(file, ProfileViews::kNegativeYawTag);
    for (const PatchExperts* view : {&model.profiles.positive_yaw, &model.profiles.negative_yaw})
      if (view->num_landmarks() != model.shape.num_points())
        throw Error(path + ": corrupt model (a profile view and the shape model disagree on the landmarks)");
  }
  if (file.has(kStillPatchesTag)) {
    model.still_patches = PatchExperts::read(file, kStillPatchesTag);
    if (model.still_patches.num_landmarks() != model.shape.num_points())
      throw Error(path +
                  ": corrupt model (the still-image patch experts and the shape model disagree on the landmarks)");
  }
  if (file.has(StartRegressor::kSectionTag)) {
    model.start_regressor = StartRegressor::read(file);
    if (model.start_regressor.num_points() != model.shape.num_points() ||
        model.start_regressor.shape_modes() > model.shape.num_modes())
      throw Error(path + ": corrupt model (start regressor and shape model disagree)");
  }
  if (file.has(TextureRegressor::kSectionTag)) {
    model.texture_regressor = TextureRegressor::read(file);
    if (model.texture_regressor.num_points() != model.shape.num_points())
      throw Error(path + ": corrupt model (texture regressor and shape model disagree on the landmarks)");
  }
  if (file.has(kFineTextureRegressorTags.regression)) {
    model.fine_texture_regressor = TextureRegressor::read(file, kFineTextureRegressorTags);
    if (model.fine_texture_regressor.num_points() != model.shape.num_points())
      throw Error(path + ": corrupt model (fine texture regressor and shape model disagree on the landmarks)");
  }
  if (file.has(ResponseMapRegressor::kSectionTag)) {
    model.response_map_regressor = ResponseMapRegressor::read(file);
    if (model.response_map_regressor.num_points() != model.shape.num_points() ||
        model.response_map_regressor.scale() >= model.still_image_patches().num_scales())
      throw Error(path + ": corrupt model (the response maps' regressor and the patch experts disagree)");
  }
  if (file.has(make_tag("LREF"))) {
    model.refiner = LandmarkRefiner::read(file);
    if (model.refiner.num_points() != model.shape.num_points())
      throw Error(path + ": corrupt model (landmark refiner and shape model disagree on the landmarks)");
  }
  if (file.has(HeadPoseEstimator::kSectionTag)) {
    model.head_pose = HeadPoseEstimator::read(file);
    if (model.head_pose.mean_head().rows() != model.shape.num_points())
      throw Error(path + ": corrupt model (mean 3D head and shape model disagree on the landmarks)");
  }
  if (file.has(kLabelOffsetTag)) {
    ByteReader in = file.reader(kLabelOffsetTag, kLabelOffsetVersion);
    model.label_x_offset = in.f64();
    in.expect_end();
    if (!(std::abs(model.label_x_offset) <= kMaxLabelOffset)) in.fail("corrupt (label x offset beyond 10 px)");
  }
  if (model.patches.num_landmarks() != model.shape.num_points())
    throw Error(path + ": corrupt model (patch experts and shape model disagree on the landmarks)");
  if (!model.texture.empty() && model.texture.warp().reference().rows() != model.shape.num_points())
    throw Error(path + ": corrupt model (texture frame and shape model disagree on the landmarks)");
  return model;
}

void FaceModel::save(const fs::path& path) const {
  ModelFile file;
  shape.write(file);
  if (!texture.empty()) texture.write(file);
  if (!texture_regressor.empty()) texture_regressor.write(file);
  if (!fine_texture_regressor.empty()) fine_texture_regressor.write(file, kFineTextureRegressorTags);
  patches.write(file);
  if (!still_patches.empty()) still_patches.write(file, kStillPatchesTag);
  if (!profiles.empty()) {
    profiles.positive_yaw.write(file, ProfileViews::kPositiveYawTag);
    profiles.negative_yaw.write(file, ProfileViews::kNegativeYawTag);
  }
  initialiser.write(file);
  if (!start_regressor.empty()) start_regressor.write(file);
  if (!response_map_regressor.empty()) response_map_regressor.write(file);
  if (!refiner.empty()) refiner.write(file);
  if (!head_pose.empty()) head_pose.write(file);
  ByteWriter label_offset;
  label_offset.f64(label_x_offset);
  file.add(kLabelOffsetTag, kLabelOffsetVersion, label_offset);
  file.save(path);
}

ShapeParameters initial_estimate(const FaceModel& model, const cv::Mat& gray, const FaceDetection& detection) {
  return model.start_regressor.refine(gray, model.initialiser.initial(detection), model.shape);
}

HeadPoseEstimator head_pose_estimator(const FaceModel& model, const fs::path& landmarks_3d) {
  return landmarks_3d.empty() ? model.head_pose : HeadPoseEstimator::load_landmarks_3d(landmarks_3d);
}

namespace {

// A file shipped in models/: $<env_variable> if set, else <prefix>/share/facetrack/models/ beside
// the running executable's install prefix (<prefix>/bin/ft-track), else the source tree's models/
// (a build tree). Throws Error listing the places looked at.
fs::path find_shipped_model(const std::string& file_name, const char* env_variable, const char* what) {
  if (const char* env = std::getenv(env_variable); env && *env) return env;
  std::vector<fs::path> candidates;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) candidates.push_back(exe.parent_path().parent_path() / "share" / "facetrack" / "models" / file_name);
#ifdef FACETRACK_SOURCE_MODEL_DIR
  candidates.push_back(fs::path(FACETRACK_SOURCE_MODEL_DIR) / file_name);
#endif
  for (const auto& c : candidates)
    if (fs::is_regular_file(c, ec)) return c;
  std::string looked;
  for (const auto& c : candidates) looked += " " + c.string();
  throw Error(std::string("the shipped ") + what + " was not found (looked at:" + looked + "); pass its path or set " +
              env_variable);
}

}  // namespace

fs::path default_model_path() {
  return find_shipped_model("face68.ftm", "FACETRACK_MODEL", "model");
}

fs::path default_animation_prior_path() {
  return find_shipped_model("animation-prior.ftm", "FACETRACK_PRIOR", "animation prior");
}

}  // namespace facetrack
