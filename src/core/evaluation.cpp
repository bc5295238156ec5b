#include "facetrack/core/evaluation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>

#include "facetrack/core/error.hpp"

namespace facetrack {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void check_same_size(const Shape2D& estimate, const Shape2D& truth, const char* measure) {
  if (estimate.rows() != truth.rows() || truth.rows() == 0)
    throw Error(std::string(measure) + ": the estimate has " + std::to_string(estimate.rows()) +
                " points and the truth " + std::to_string(truth.rows()) + "; both need the same, non-zero number");
}

// The truth's inter-ocular distance, checked: both shapes must be 68-point iBUG shapes.
double checked_inter_ocular_distance(const Shape2D& estimate, const Shape2D& truth) {
  check_same_size(estimate, truth, "inter-ocular NME");
  if (truth.rows() != ibug68::kNumPoints)
    throw Error("inter-ocular NME: needs 68-point shapes, got " + std::to_string(truth.rows()));
  const double distance = ibug68::inter_ocular_distance(truth);
  if (!(distance > 0)) throw Error("inter-ocular NME: the true outer eye corners (36, 45) coincide");
  return distance;
}

double mean_distance(const Shape2D& estimate, const Shape2D& truth, int first, int last) {
  return (estimate.middleRows(first, last - first) - truth.middleRows(first, last - first)).rowwise().norm().mean();
}

double median_of(std::vector<double> values) {
  const std::size_t half = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + half, values.end());
  const double upper = values[half];
  if (values.size() % 2 == 1) return upper;
  const double lower = *std::max_element(values.begin(), values.begin() + half);
  return (lower + upper) / 2;
}

std::vector<double> found_errors(const ImageErrors& errors) {
  std::vector<double> found;
  for (const auto& error : errors)
    if (error) found.push_back(*error);
  return found;
}

}  // namespace

double inter_ocular_nme(const Shape2D& estimate, const Shape2D& truth) {
  const double distance = checked_inter_ocular_distance(estimate, truth);
  return mean_distance(estimate, truth, 0, ibug68::kNumPoints) / distance;
}

double region_nme(const Shape2D& estimate, const Shape2D& truth, const ibug68::Region& region) {
  const double distance = checked_inter_ocular_distance(estimate, truth);
  if (region.first < 0 || region.last > ibug68::kNumPoints || region.first >= region.last)
    throw Error(std::string("region NME: region '") + region.name + "' is not a point range within 0-67");
  return mean_distance(estimate, truth, region.first, region.last) / distance;
}

double rmse_pixels(const Shape2D& estimate, const Shape2D& truth) {
  check_same_size(estimate, truth, "RMSE");
  return std::sqrt((estimate - truth).rowwise().squaredNorm().mean());
}

ErrorSummary summarise_errors(const ImageErrors& errors, double threshold) {
  if (!(threshold > 0)) throw Error("error summary: the failure threshold must be positive");
  const std::vector<double> found = found_errors(errors);
  ErrorSummary summary;
  summary.images = static_cast<int>(errors.size());
  summary.found = static_cast<int>(found.size());
  summary.mean = found.empty() ? kNaN : std::accumulate(found.begin(), found.end(), 0.0) / double(found.size());
  summary.median = found.empty() ? kNaN : median_of(found);
  if (errors.empty()) {
    summary.failure_rate = summary.auc = kNaN;
    return summary;
  }
  const auto within = std::count_if(found.begin(), found.end(), [&](double e) { return e <= threshold; });
  summary.failure_rate = 1.0 - double(within) / double(errors.size());
  double area = 0;  // the closed form of the CED's integral, see the header
  for (double e : found) area += std::max(0.0, threshold - e) / threshold;
  summary.auc = area / double(errors.size());
  return summary;
}

std::vector<CurvePoint> cumulative_error_curve(const ImageErrors& errors, double max_error, int samples) {
  if (!(max_error > 0) || samples < 1)
    throw Error("cumulative error curve: needs a positive maximum error and at least one sample");
  std::vector<double> found = found_errors(errors);
  std::sort(found.begin(), found.end());
  const double images = std::max<double>(1.0, double(errors.size()));
  std::vector<CurvePoint> curve;
  curve.reserve(samples + 1);
  for (int k = 0; k <= samples; ++k) {
    const double e = max_error * k / samples;
    const auto at_most = std::upper_bound(found.begin(), found.end(), e) - found.begin();
    curve.push_back({e, double(at_most) / images});
  }
  return curve;
}

}  // namespace facetrack
