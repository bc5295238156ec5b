#pragma once
// The fitter of the paper's sections 2.1-2.3: from an initial shape, find the pose q and the
// shape parameters p that best explain the patch experts' response maps under the shape prior
// (the CLM's eq. 6), optionally with the AAM texture term (eq. 8).
//
// The fit runs coarse to fine over the patch experts' reference scales. At each scale the image
// is warped once into that scale's reference frame (without the face's in-plane rotation and at
// a fixed inter-ocular distance), and then each iteration computes the response maps around the
// current landmarks, approximates each by a Gaussian (eq. 5) or a kernel density (regularised
// landmark mean-shift), and takes one regularised Gauss-Newton step (eqs. 12 and 17): first
// rigid steps (pose only), then full steps (pose and shape).
//
// With FitMethod::ClmAam (the paper's improved CLM) each step also linearises the texture term
// Q_aam and solves the combined system H = (1 - w) H_c + w K H_a, g = (1 - w) g_c + w K g_a
// (eqs. 11 and 15). The shape prior is added to H at full weight, as in the plain CLM, so that
// w = 1 (texture only) stays regularised. The texture term's step comes one of two ways
// (FitOptions::texture_descent): the paper's project-out linearisation of the eye and lip
// pixels (or the whole face's, as the texture model was trained) through the piecewise-affine
// warp, with the appearance basis projected out (eq. 14); or learned: a TextureRegressor reads
// the texture at the current shape and predicts where each landmark should be, and Q_aam is the
// weighted distance to those targets. The learned step is the still-image default, the paper's
// the Tracker's (docs/results.md compares them).

#include <array>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "facetrack/core/enum_words.hpp"
#include "facetrack/core/geometry.hpp"
#include "facetrack/models/shape_model.hpp"
#include "facetrack/models/texture_model.hpp"
#include "facetrack/models/texture_regressor.hpp"
#include "facetrack/patches/patch_experts.hpp"

namespace facetrack {

namespace detail {
class TextureTerm;
}

enum class ResponseApproximation {
  Gaussian,      // the paper's eq. 5: mean at the peak, probability-weighted covariance
  KdeMeanShift,  // Saragih et al.'s regularised landmark mean-shift: Gaussian-kernel density
};
const char* to_string(ResponseApproximation approximation);  // "gaussian" or "kde"

enum class FitMethod {
  Clm,     // the patch experts and the shape prior only (the paper's eq. 6)
  ClmAam,  // plus the AAM global texture term (eq. 8); needs a texture model
};
const char* to_string(FitMethod method);  // "clm" or "clm+aam"

// How K of eq. 8 makes Q_aam commensurate with Q_clm. It is chosen once per fit, at the first
// step that uses the texture (the initial estimate), from the two terms' Gauss-Newton
// quantities there, and then held fixed so that the objective does not change under the fit.
enum class TextureScaling {
  HessianTrace,  // K = trace(H_c) / trace(H_a): the two terms pull equally hard per unit step
  CostRatio,     // K = Q_clm / Q_aam (the landmark part of Q_clm, without the prior)
};
const char* to_string(TextureScaling scaling);  // "trace" or "cost"

// How the texture term of eq. 8 makes its Gauss-Newton step.
enum class TextureDescent {
  // Learned when the fitter is given a texture regressor (models from ft-train have one), else
  // ProjectOut.
  Auto,
  // The paper's eqs. 13-16: the texture residual's steepest-descent images through the warp,
  // with the appearance basis projected out (eq. 14).
  ProjectOut,
  // The model's TextureRegressor: the landmark correction it predicts from the texture residual
  // at the current shape gives each landmark a target, and Q_aam = 1/2 sum |x_i - target_i|^2,
  // each coordinate weighted by the inverse of the variance the regressor left in training, is
  // linearised like the patch experts' term. Needs a model trained with one (ft-train makes it
  // unless --no-texture-regressor).
  Learned,
};
const char* to_string(TextureDescent descent);  // "auto", "learned" or "project-out"

// The words of the enums above (facetrack/core/enum_words.hpp: parse_enum<FitMethod>("clm")).
template <>
struct EnumWords<ResponseApproximation> {
  static constexpr const char* kind = "response approximation";
  static constexpr std::array<EnumWord<ResponseApproximation>, 2> words{
      {{ResponseApproximation::Gaussian, "gaussian"}, {ResponseApproximation::KdeMeanShift, "kde"}}};
};
template <>
struct EnumWords<FitMethod> {
  static constexpr const char* kind = "fit method";
  static constexpr std::array<EnumWord<FitMethod>, 2> words{{{FitMethod::Clm, "clm"}, {FitMethod::ClmAam, "clm+aam"}}};
};
template <>
struct EnumWords<TextureScaling> {
  static constexpr const char* kind = "texture scaling";
  static constexpr std::array<EnumWord<TextureScaling>, 2> words{
      {{TextureScaling::HessianTrace, "trace"}, {TextureScaling::CostRatio, "cost"}}};
};
template <>
struct EnumWords<TextureDescent> {
  static constexpr const char* kind = "texture descent";
  static constexpr std::array<EnumWord<TextureDescent>, 3> words{{{TextureDescent::Auto, "auto"},
                                                                  {TextureDescent::Learned, "learned"},
                                                                  {TextureDescent::ProjectOut, "project-out"}}};
};

// The defaults are the still-image fit of ft-track and ft-eval (clm+aam with the learned texture
// step, from the start regressor's estimate): each is the value that measured best on the dev
// split, in the tables of docs/results.md ("CLM on still images", "CLM + AAM texture term").
// Window sizes, covariances and tolerances are in reference-frame pixels (reference_frame.hpp),
// whatever the face's size in the image.
struct FitOptions {
  // Search window (odd) for each patch scale, coarse to fine; one level of the fit per entry.
  // Fewer entries than scales use the finest scales only. The default suits a start from the
  // start regressor (StartRegressor); a start from a bare detector box needs wider windows over
  // more levels, such as {15, 11, 9}.
  std::vector<int> windows{7, 5};
  // Pose-only steps at the start of each level, then full steps (at most 100 each).
  int rigid_iterations = 1;
  int iterations = 3;
  // Weight of the shape prior ||p||^2 / Lambda against the landmark terms (1 = the paper's eq. 6;
  // above 1 holds the shape closer to the mean). 1.5 with the two learned texture steps, whose
  // targets hold the shape too: the fit-split model's dev split 3.25% -> 3.23% mean NME against
  // 2 (115 photos better, 84 worse; 1.25 and 1.75 3.23 and 3.24). The plain CLM fits that the
  // texture regressors learn from keep 2 (TextureRegressorTrainingOptions::fit), and so does the
  // tracker's detection fit (TrackerOptions::detection_fit); docs/results.md, "The shape prior's
  // weight after the fine texture step".
  double prior_weight = 1.5;
  // Parameters are clamped to +- clamp_sd standard deviations after every step.
  double clamp_sd = 3.0;
  // The fit moves the first this many shape modes (the largest) and leaves the others where the
  // start put them; 0 = all. A speed knob for tracking: the frame-to-frame fits moving 25 of the
  // shipped model's 45 modes take a seventh less time per frame, at a cost to the avatar's mouth
  // and symmetry (docs/results.md, "The shape model's modes").
  int shape_modes = 0;
  // A level stops early when no landmark moves more than this (reference-frame pixels).
  double tolerance = 0.01;
  ResponseApproximation approximation = ResponseApproximation::Gaussian;
  // The approximation of the last (finest) level, which starts close to the answer: the kernel
  // density keeps every nearby mode of the map, so it can localise more precisely than one peak.
  ResponseApproximation final_approximation = ResponseApproximation::Gaussian;
  // Gaussian: a floor added to every covariance (px^2), so that a single sharp peak does not
  // get unbounded weight; the peak is refined to sub-pixel by a parabola through its neighbours.
  double covariance_floor = 0.25;
  bool subpixel_peak = true;
  // KDE mean-shift: the kernel's standard deviation (reference-frame pixels).
  double kde_sigma = 1.5;
  // The calibrated maps are sharp (they are fitted to say "this pixel" against all others); a
  // temperature above 1 flattens them, per level (coarse to fine; the last entry repeats), so
  // that a wrong peak in a coarse map does not pull as hard as a right one in a fine map.
  std::vector<double> temperatures{1.0};
  // Compute the landmarks' response maps in parallel (OpenMP).
  bool parallel = false;

  // The objective. ClmAam needs a Fitter constructor that is given a texture model (or, for the
  // learned descent, a texture regressor).
  FitMethod method = FitMethod::ClmAam;
  // w of eq. 8 in [0, 1]: 0 is the plain CLM's objective, 1 the texture's alone (plus the prior).
  // With adaptive_texture_weight it is w1, the weight of the first texture step. The Tracker
  // uses the paper's 0.6 (TrackerOptions).
  double texture_weight = 0.4;
  // The paper's eq. 18: w_i = exp(-a (Q_aam(i-1) / Q_0)^2) with a = -ln w1 (eq. 19), so that the
  // texture pulls harder as it comes to match.
  bool adaptive_texture_weight = false;
  // Adaptive weight: stop updating w after this many texture steps and keep the last value
  // (the paper's speed trick); 0 = update at every step.
  int texture_weight_update_iterations = 0;
  TextureScaling texture_scaling = TextureScaling::HessianTrace;
  // A constant factor on K, for experiments (1 = K as chosen by texture_scaling).
  double texture_scale_factor = 1.0;
  // The texture term is used at this many of the finest levels (0 or more than there are: all).
  int texture_levels = 1;
  // Project-out descent: appearance modes projected out of the texture term (0 = all of the
  // model's). With many modes the appearance model also explains misalignment, so the term
  // loses its grip on the landmarks.
  int texture_modes = 10;
  // Gaussian smoothing (level-frame pixels, 0 = none) of the image the texture is sampled from.
  double texture_blur = 0.0;
  // The texture term's step. The Tracker asks for ProjectOut (TrackerOptions), which follows the
  // lids and lips of a video better than the learned step.
  TextureDescent texture_descent = TextureDescent::Auto;

  void validate() const;  // throws Error
};

enum class FitStatus {
  Converged,      // the finest level stopped because the shape no longer moved
  MaxIterations,  // every iteration of the finest level was used; the result is still the best estimate
  // The Gauss-Newton system of the finest level had no finite solution (a degenerate system,
  // e.g. a flat image where no patch expert responds): the estimate before that step is
  // returned, with its confidence.
  NonFiniteStep,
  // No fit (confidence 0, the shape is the start): the start pose is not finite or its scale
  // is not positive (a corrupt model or a caller's bug; a lost face looks different: a low
  // confidence).
  BadStart,
  // No fit (confidence 0): the estimate ran off to a degenerate pose or to coordinates no image
  // has; the shape is where it ran off.
  Diverged,
};
const char* to_string(FitStatus status);  // "converged", "max_iterations", ...

template <>
struct EnumWords<FitStatus> {
  static constexpr const char* kind = "fit status";
  static constexpr std::array<EnumWord<FitStatus>, 5> words{{{FitStatus::Converged, "converged"},
                                                             {FitStatus::MaxIterations, "max_iterations"},
                                                             {FitStatus::NonFiniteStep, "non_finite_step"},
                                                             {FitStatus::BadStart, "bad_start"},
                                                             {FitStatus::Diverged, "diverged"}}};
};

struct FitResult {
  FitStatus status = FitStatus::MaxIterations;
  std::string reason;      // one sentence saying why the fit stopped
  Shape2D shape;           // the fitted landmarks in image coordinates
  ShapeParameters params;  // p (clamped) and the model-to-image pose q
  int iterations = 0;      // Gauss-Newton steps taken over all levels
  double cost = 0.0;       // Q_clm of eq. 6 at the last step of the finest level
  // ClmAam only (0 otherwise): Q_aam at the last texture step (eq. 9, or for the learned step
  // the weighted distance to its targets), the weight w and the scale K used there.
  double texture_cost = 0.0;
  double texture_weight = 0.0;
  double texture_scale = 0.0;
  // The mean calibrated patch probability (eq. 3) at the returned landmarks, with the patch
  // experts of the finest level, in [0, 1]; 0 for BadStart and Diverged.
  double confidence = 0.0;

  // No landmarks to use: the start was not a face's pose, or the fit diverged.
  bool failed() const { return status == FitStatus::BadStart || status == FitStatus::Diverged; }
};

class Fitter {
 public:
  // The models must outlive the fitter. Throws Error if the options are invalid or the models
  // do not belong together.
  // The plain CLM: options.method must be Clm (not the default).
  Fitter(const ShapeModel& shape_model, const PatchExperts& patch_experts, FitOptions options);
  // With a texture model (may be null, or empty, when options.method is Clm); it must be over
  // the same landmarks as the shape model and outlive the fitter.
  Fitter(const ShapeModel& shape_model, const PatchExperts& patch_experts, const TextureModel* texture_model,
         FitOptions options = {});
  // With a texture model and its regressor (either may be null: the learned descent needs the
  // regressor, the project-out descent the texture model); both must outlive the fitter.
  Fitter(const ShapeModel& shape_model, const PatchExperts& patch_experts, const TextureModel* texture_model,
         const TextureRegressor* texture_regressor, FitOptions options = {});

  // Fits from `initial` (model parameters and model-to-image pose) in `image` (8-bit grey).
  FitResult fit(const cv::Mat& image, const ShapeParameters& initial) const;

  // A copy of this fitter whose texture term measures the residual from `mean` instead of the
  // texture model's mean A0: a template for one face (the Tracker's own texture). `mean` is over
  // the texture model's pixels and normalised as sampled textures are; the appearance modes
  // projected out stay the model's. Only for a ClmAam fitter with the ProjectOut descent (the
  // learned step's regressor was trained on residuals from the model's mean).
  Fitter with_texture_template(const Eigen::VectorXf& mean) const;

  const FitOptions& options() const { return options_; }
  // The texture descent in use (Auto resolved): ProjectOut or Learned.
  TextureDescent texture_descent() const { return descent_; }

 private:
  const ShapeModel& shape_model_;
  const PatchExperts& patch_experts_;
  FitOptions options_;
  TextureDescent descent_ = TextureDescent::ProjectOut;
  // The texture term's precomputed per-pixel warp data (ClmAam only; shared by copies).
  std::shared_ptr<const detail::TextureTerm> texture_term_;
};

}  // namespace facetrack
