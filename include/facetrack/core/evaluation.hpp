#pragma once
// Landmark accuracy measures, as the face alignment literature reports them (300-W).
//
// The error of one image is the mean point-to-point distance between the estimated and the
// true landmarks divided by the distance between the true outer eye corners (points 36 and 45):
// the inter-ocular normalised mean error, NME. Dividing by a face size makes images of
// different resolutions comparable; the outer eye corners are used because they are marked
// reliably on every face, frontal or not.
//
// A set of images is summarised by the mean and median NME of the images where a face was
// found, the failure rate, and the area under the cumulative error distribution (AUC) up to the
// failure threshold. The AUC is the one figure that rewards both accuracy and robustness: an
// image not found counts as an error above the threshold.

#include <optional>
#include <vector>

#include "facetrack/core/geometry.hpp"
#include "facetrack/core/landmarks.hpp"

namespace facetrack {

// The NME of one image: mean |estimate_i - truth_i| over the 68 points divided by the truth's
// inter-ocular distance. Throws Error unless both shapes have 68 points and the truth's outer
// eye corners are apart.
double inter_ocular_nme(const Shape2D& estimate, const Shape2D& truth);

// The same over the points of one region only (e.g. ibug68::kRegions[0], the jaw), still divided
// by the whole face's inter-ocular distance, so that the regions of one face add up: the
// point-weighted mean of the regions' NMEs is the NME. Shows where a method goes wrong.
double region_nme(const Shape2D& estimate, const Shape2D& truth, const ibug68::Region& region);

// The root mean square point-to-point distance in pixels, sqrt(mean_i |estimate_i - truth_i|^2):
// an unnormalised figure that, beside the mean face size, tells how far off points are in the
// image itself (RMSE weighs large misses more than the NME's plain mean does). Throws Error for
// shapes of different sizes or with no points.
double rmse_pixels(const Shape2D& estimate, const Shape2D& truth);

// The NME of each image of a set; nullopt where no face was found.
using ImageErrors = std::vector<std::optional<double>>;

// Default failure threshold: NME above 8% of the inter-ocular distance (the 300-W convention),
// which is about where a point visibly leaves its feature.
constexpr double kDefaultFailureThreshold = 0.08;

struct ErrorSummary {
  int images = 0;  // all images, found or not
  int found = 0;   // images with an NME
  // Over the found images only (NaN when none was found): how accurate the method is where it
  // works. Compare methods on the images that all of them found, or these hide failures.
  double mean = 0.0;
  double median = 0.0;
  // Fraction of all images with NME > threshold or not found (NaN for no images).
  double failure_rate = 0.0;
  // Area under the cumulative error distribution from 0 to the threshold, divided by the
  // threshold, so 1 means every image is perfect and 0 every image failed (NaN for no images).
  double auc = 0.0;
};

// Summarises a set. The AUC is computed exactly rather than from a sampled curve: the
// distribution CED(e) = (images with NME <= e) / images is a step function, and its integral
// over [0, T] divided by T is the mean over all images of max(0, T - NME) / T (0 for images not
// found). `threshold` must be positive (Error otherwise).
ErrorSummary summarise_errors(const ImageErrors& errors, double threshold = kDefaultFailureThreshold);

// One point of a cumulative error distribution.
struct CurvePoint {
  double error = 0.0;     // NME
  double fraction = 0.0;  // of all images (found or not) whose NME is at most `error`
};

// The cumulative error distribution at `samples` + 1 evenly spaced errors from 0 to max_error,
// for plotting (images not found never count, so a curve ends below 1 when some were missed).
// Throws Error for max_error <= 0 or samples < 1.
std::vector<CurvePoint> cumulative_error_curve(const ImageErrors& errors, double max_error = kDefaultFailureThreshold,
                                               int samples = 200);

}  // namespace facetrack
