#include "facetrack/fit/fine_texture_step.hpp"

#include <cmath>

#include "facetrack/core/error.hpp"

namespace facetrack {

void FineTextureStepOptions::validate() const {
  if (window < 1 || window % 2 == 0 || window > 31)
    throw Error("fine texture step: the window must be odd, in [1, 31]");
  if (!(texture_weight > 0.0 && texture_weight <= 1.0))
    throw Error("fine texture step: the texture weight must be in (0, 1]");
}

namespace {

// The still-image fit's options for one more level at the finest scale, with the learned step.
FitOptions fine_level_options(FitOptions still_fit, const FineTextureStepOptions& options) {
  still_fit.windows = {options.window};
  still_fit.temperatures = {still_fit.temperatures.back()};
  still_fit.method = FitMethod::ClmAam;
  still_fit.texture_descent = TextureDescent::Learned;
  still_fit.texture_weight = options.texture_weight;
  still_fit.texture_levels = 1;
  return still_fit;
}

}  // namespace

FineTextureStep::FineTextureStep(const ShapeModel& shape_model, const PatchExperts& patch_experts,
                                 const TextureRegressor* fine_regressor, const FitOptions& still_fit,
                                 FineTextureStepOptions options) {
  options.validate();
  if (!options.enabled || !fine_regressor || fine_regressor->empty()) return;
  // It continues the learned texture step; a fit asked for without one gets none.
  if (still_fit.method != FitMethod::ClmAam || still_fit.texture_descent == TextureDescent::ProjectOut) return;
  fitter_ = std::make_shared<const Fitter>(shape_model, patch_experts, nullptr, fine_regressor,
                                           fine_level_options(still_fit, options));
}

FitResult FineTextureStep::apply(const cv::Mat& gray, const FitResult& fit) const {
  if (!fitter_ || fit.failed()) return fit;
  FitResult fine = fitter_->fit(gray, fit.params);
  return fine.failed() ? fit : fine;
}

}  // namespace facetrack
