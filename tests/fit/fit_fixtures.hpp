#pragma once
// The fit tests' synthetic faces with patch experts trained on them (once per test binary): a
// shape model of face-like 68-point shapes, and experts at two scales that learned to find the
// blobs synthetic_blob_faces() draws at the landmarks.

#include "facetrack/models/shape_model.hpp"
#include "facetrack/patches/patch_expert_training.hpp"
#include "facetrack/patches/patch_experts.hpp"
#include "model_fixtures.hpp"
#include "synthetic_faces.hpp"

namespace facetrack::testing {

struct SyntheticSetup {
  ShapeModel model;
  PatchExperts experts;
};

inline const SyntheticSetup& synthetic_setup() {
  static const SyntheticSetup s = [] {
    SyntheticSetup out;
    out.model = synthetic_shape_model(200, 31);
    PatchTrainingOptions options;
    options.scales = {25.0, 40.0};
    out.experts = train_patch_experts(synthetic_blob_faces(out.model, 40, 32), out.model, options);
    return out;
  }();
  return s;
}

}  // namespace facetrack::testing
