// libFuzzer harness: every section reader of the face model (SHAP, TEXR, TXRF + TXRG, PTCH, PTVP,
// PTVN, INIT, SREG, HEAD) on a model file with its checksum repaired, then FaceModel::load, which also
// checks the sections against each other.

#include "facetrack/core/model_file.hpp"
#include "facetrack/models/shape_model.hpp"
#include "facetrack/models/texture_model.hpp"
#include "facetrack/models/texture_regressor.hpp"
#include "facetrack/patches/patch_experts.hpp"
#include "facetrack/track/face_initialiser.hpp"
#include "facetrack/track/face_model.hpp"
#include "facetrack/track/head_pose.hpp"
#include "facetrack/track/profile_views.hpp"
#include "facetrack/track/start_regressor.hpp"
#include "fuzz_model_input.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace facetrack;
  const auto path = fuzz::write_model_input("model.ftm", data, size);
  ModelFile file;
  try {
    file = ModelFile::load(path);
  } catch (const Error&) {
    return 0;
  }
  // Each section alone first (so that a broken one does not hide the others), then the whole
  // model with its cross-checks, when every section read.
  bool all_read = true;
  const auto read_if_present = [&](const SectionTag& tag, auto&& read) {
    if (!file.has(tag)) return;
    try {
      read();
    } catch (const Error&) {
      all_read = false;
    }
  };
  read_if_present(ShapeModel::kSectionTag, [&] { ShapeModel::read(file); });
  read_if_present(TextureModel::kSectionTag, [&] { TextureModel::read(file); });
  read_if_present(TextureRegressor::kSectionTag, [&] { TextureRegressor::read(file); });
  read_if_present(PatchExperts::kSectionTag, [&] { PatchExperts::read(file); });
  read_if_present(ProfileViews::kPositiveYawTag, [&] { PatchExperts::read(file, ProfileViews::kPositiveYawTag); });
  read_if_present(ProfileViews::kNegativeYawTag, [&] { PatchExperts::read(file, ProfileViews::kNegativeYawTag); });
  read_if_present(FaceInitialiser::kSectionTag, [&] { FaceInitialiser::read(file); });
  read_if_present(StartRegressor::kSectionTag, [&] { StartRegressor::read(file); });
  read_if_present(HeadPoseEstimator::kSectionTag, [&] { HeadPoseEstimator::read(file); });
  if (all_read) fuzz::expect_error_or_success([&] { FaceModel::load(path); });
  return 0;
}
