#pragma once
// The second learned texture step: a last level of a still-image fit, whose texture term is a
// second texture regressor (FaceModel::fine_texture_regressor) trained on the fits the first one
// ends in, and which reads the texture in a frame as fine as the finest patch experts'.
//
// The first regressor reads the whole face at an inter-ocular distance of 20 px inside a fit of
// two levels: coarse enough to correct a fit that starts a few pixels off. Where it ends the
// remaining error is about a pixel of that frame, and a finer frame of the same face says more
// about it: the fit-split model's dev split 3.36% -> 3.25% mean NME, every region better, 132
// photos better and 67 worse, with the second regressor reading the face at 50 px (docs/results.md,
// "A second, finer texture step"). The step is one more Gauss-Newton level at the finest patch
// scale, from where the fit ended, with a small search window: the patch experts and the shape
// prior keep the regression's correction to shapes a face can take.

#include <memory>
#include <opencv2/core.hpp>

#include "facetrack/fit/fitter.hpp"

namespace facetrack {

struct FineTextureStepOptions {
  bool enabled = true;
  // The level's search window (odd, finest-scale reference-frame pixels): the fit it starts from
  // is near the answer. w of eq. 8 for this level: the second regressor's targets are closer to
  // the truth than the first's, so they may pull harder than the still-image fit's 0.4. Window 3
  // at w 0.6 measured best of windows 3 and 5 at w 0.4, 0.6 and 0.8 (docs/results.md).
  int window = 3;
  double texture_weight = 0.6;

  void validate() const;  // throws Error
};

class FineTextureStep {
 public:
  // Inactive: apply() returns its fit.
  FineTextureStep() = default;
  // Inactive when `fine_regressor` is null or empty, options.enabled is false, or `still_fit` has no
  // learned texture step to continue (the plain CLM, or the project-out descent). `still_fit` is
  // the fit the step follows (its iterations, prior and tolerances are kept). The models must outlive
  // the step. Throws Error if the options are invalid or the models do not belong together.
  FineTextureStep(const ShapeModel& shape_model, const PatchExperts& patch_experts,
                  const TextureRegressor* fine_regressor, const FitOptions& still_fit,
                  FineTextureStepOptions options = {});

  bool active() const { return fitter_ != nullptr; }
  // `fit` moved by the step, its confidence measured where it ends. A fit that failed (no start
  // or diverged) is returned as it is, and so is the fit when the step itself fails.
  FitResult apply(const cv::Mat& gray, const FitResult& fit) const;

 private:
  std::shared_ptr<const Fitter> fitter_;  // shared by copies (a Fitter holds references)
};

}  // namespace facetrack
