#pragma once
// Training the texture regressor (facetrack/models/texture_regressor.hpp): its texture frame and mean
// texture are learned from the training faces at their true landmarks, then the plain CLM fits
// every training face (and its mirror) from a few starts near the truth, seen whole and once
// behind a synthetic occluder over the lower face, the texture is sampled at each fit exactly as
// the fitter samples it, and ridge regression learns the landmark correction each fit needed from
// its texture residual.
//
// The starts are the truth moved by random pose and shape errors, so that the fits end about as
// far from the truth as the CLM's fits of unseen faces do: the regressor then learns the errors
// the CLM makes, not arbitrary ones (trained on random perturbations without the CLM fit it
// does not gain; docs/results.md, "The learned texture step").

#include <cstdint>
#include <functional>
#include <vector>

#include "facetrack/core/dataset.hpp"
#include "facetrack/core/landmarks.hpp"
#include "facetrack/fit/fitter.hpp"
#include "facetrack/models/shape_model.hpp"
#include "facetrack/models/texture_model_training.hpp"
#include "facetrack/models/texture_regressor.hpp"
#include "facetrack/patches/patch_experts.hpp"

namespace facetrack {

struct TextureRegressorTrainingOptions {
  // Fits per face and per mirror.
  int starts_per_face = 6;
  // And this many more of the face with its lower part behind a synthetic occluder
  // (LowerFaceOccluder: its line from 0.1 to 0.6 of the way from the chin up to the nose's base,
  // tilted by up to 20 degrees, of any grey, a little shaded and noisy), from starts drawn alike:
  // the regressor then learns where a hidden chin and mouth lie from the face that is seen, as
  // the CLM's fit of such a face is pulled up to the occluder's edge. With 1 for both regressors
  // the fit-split model's dev photos behind a flat wall 4.10% -> 4.02% and 3.95% -> 3.86% (the
  // wall 0.3 and 0.5 of the way up), the dev split itself 3.21% -> 3.20%; 2 gained more behind
  // the walls and lost on the dev split (docs/results.md, "Synthetic occluders").
  int occluded_starts_per_face = 1;
  // The starts' errors: each shape parameter by this many of its mode's standard deviations,
  // the scale in log units, the rotation in degrees and the translation in inter-ocular
  // distances (standard deviations of normal draws).
  double shape_sd = 0.6;
  double scale_sd = 0.02;
  double rotation_sd_degrees = 2.0;
  double translation_sd = 0.05;
  // Ridge strength relative to the mean squared norm of a feature vector (the result is not
  // sensitive to it, nor to the number of starts or their errors: docs/results.md).
  double ridge = 3.0;
  // The texture frame the regressor reads: the whole face at an inter-ocular distance of 20 px,
  // which measured as well as a finer frame and better than the paper's eyes and lips.
  TextureModelTrainingOptions texture = [] {
    TextureModelTrainingOptions o;
    o.region = TextureRegion::Face;
    o.frame_inter_ocular = 20.0;
    return o;
  }();
  // What the regressor reads (facetrack/models/texture_regressor.hpp).
  TextureFeatureOptions features;
  Mirroring mirroring;  // also learn from the mirror of every training face
  std::uint64_t seed = 1;
  // The fit from each start (its method is taken as the plain CLM's); the fitter's finest level
  // is the frame the texture is sampled in. The shape prior at weight 2, the plain CLM's best,
  // rather than the still-image fit's 1.5: the regressors trained on fits at 1.5 gave the dev
  // split 3.24% against 3.23% (docs/results.md, "The shape prior's weight after the fine texture
  // step").
  FitOptions fit = [] {
    FitOptions o;
    o.prior_weight = 2.0;
    return o;
  }();

  void validate() const;  // throws Error
};

// What training measured over its own fits: their mean NME before and after the correction.
struct TextureRegressorSummary {
  int training_fits = 0;
  double fitted_nme = 0.0;
  double corrected_nme = 0.0;
};

// The fewest usable faces train_texture_regressor() accepts.
constexpr int kTextureRegressorMinFaces = 20;

// `images` are 8-bit grey with their landmarks. `progress(done, total)` (optional) counts
// images in the fitting pass. With `first_stage` (a regressor over the same landmarks) the fits
// learned from are clm+aam fits with its learned step instead of the plain CLM's: the regressor
// then learns what that step leaves (FaceModel::fine_texture_regressor, fine_texture_step.hpp). Throws Error if fewer
// than kTextureRegressorMinFaces faces are usable or the models do not belong together.
TextureRegressor train_texture_regressor(const std::vector<LabelledImage>& images, const ShapeModel& shape_model,
                                         const PatchExperts& patch_experts,
                                         const TextureRegressorTrainingOptions& options = {},
                                         TextureRegressorSummary* summary = nullptr,
                                         const std::function<void(int, int)>& progress = {},
                                         const TextureRegressor* first_stage = nullptr);

}  // namespace facetrack
