#pragma once
// The CLM fitter of the paper's section 2.1 (and, from issue 4, the CLM + AAM texture fitter of
// sections 2.2-2.3): from an initial shape, find the pose q and shape parameters p that best
// explain the patch experts' response maps under the shape prior (eq. 6).
//
// The fit runs coarse to fine over the patch experts' reference scales. At each scale the image
// is warped once into that scale's reference frame (without the face's in-plane rotation and at
// a fixed inter-ocular distance), and then each iteration computes the response maps around the
// current landmarks, approximates each by a Gaussian (eq. 5) or a kernel density (regularised
// landmark mean-shift), and takes one regularised Gauss-Newton step (eqs. 12 and 17): first
// rigid steps (pose only), then full steps (pose and shape).

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "facetrack/geometry.hpp"
#include "facetrack/patch_experts.hpp"
#include "facetrack/shape_model.hpp"

namespace facetrack {

enum class ResponseApproximation {
  Gaussian,      // the paper's eq. 5: mean at the peak, probability-weighted covariance
  KdeMeanShift,  // Saragih et al.'s regularised landmark mean-shift: Gaussian-kernel density
};

struct FitOptions {
  // Search window (odd, in reference-frame pixels) for each patch scale, coarse to fine; one
  // level of the fit per entry. Fewer entries than scales use the finest scales only.
  std::vector<int> windows{15, 11, 9};
  // Pose-only steps at the start of each level, then full steps.
  // (Measured on the dev split with bench_fit: 2 + 4 steps cost 1.5x the time of 1 + 3 for
  // 0.05 points of NME; docs/results.md.)
  int rigid_iterations = 1;
  int iterations = 3;
  // Weight of the shape prior ||p||^2 / Lambda against the landmark terms (1 = the paper's eq. 6).
  double prior_weight = 1.0;
  // Parameters are clamped to +- clamp_sd standard deviations after every step.
  double clamp_sd = 3.0;
  // A level stops early when no landmark moves more than this (reference-frame pixels).
  double tolerance = 0.01;
  ResponseApproximation approximation = ResponseApproximation::Gaussian;
  // The approximation of the last (finest) level, which starts close to the answer: the kernel
  // density keeps every nearby mode of the map, so it localises more precisely than one peak.
  ResponseApproximation final_approximation = ResponseApproximation::Gaussian;
  // Gaussian: a floor added to every covariance (px^2), so that a single sharp peak does not
  // get unbounded weight; the peak is refined to sub-pixel by a parabola through its neighbours.
  double covariance_floor = 0.25;
  bool subpixel_peak = true;
  // KDE mean-shift: the kernel's standard deviation (reference-frame pixels).
  double kde_sigma = 1.5;
  // Compute the landmarks' response maps in parallel (OpenMP).
  bool parallel = false;

  void validate() const;  // throws Error
};

enum class FitStatus {
  Converged,      // the last level stopped because the shape no longer moved
  MaxIterations,  // every iteration was used; the result is still the best estimate
};

struct FitResult {
  FitStatus status = FitStatus::MaxIterations;
  std::string reason;       // one sentence saying why the fit stopped
  Shape2D shape;            // the fitted landmarks in image coordinates
  ShapeParameters params;   // p (clamped) and the model-to-image pose q
  int iterations = 0;       // Gauss-Newton steps taken over all levels
  double cost = 0.0;        // Q_clm of eq. 6 at the end of the finest level
  double confidence = 0.0;  // mean calibrated patch probability at the fitted landmarks, [0, 1]
};

const char* to_string(FitStatus status);

class Fitter {
 public:
  // The models must outlive the fitter. Throws Error if the options are invalid or the models
  // do not belong together.
  Fitter(const ShapeModel& shape_model, const PatchExperts& patch_experts, FitOptions options = {});

  // Fits from `initial` (model parameters and model-to-image pose) in `image` (8-bit grey).
  FitResult fit(const cv::Mat& image, const ShapeParameters& initial) const;

  const FitOptions& options() const { return options_; }

 private:
  const ShapeModel& shape_model_;
  const PatchExperts& patch_experts_;
  FitOptions options_;
};

}  // namespace facetrack
