#include "facetrack/core/label_offset.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "facetrack/core/error.hpp"
#include "facetrack/core/landmarks.hpp"

namespace facetrack {

namespace {

// The faces the offset is measured on: 68 points, an image, a size near the median's; at most
// max_faces of them, evenly through the list.
std::vector<const LabelledImage*> usable_faces(const std::vector<LabelledImage>& faces,
                                               const LabelOffsetOptions& options) {
  std::vector<const LabelledImage*> labelled;
  std::vector<double> sizes;
  for (const auto& face : faces) {
    if (face.image.empty() || face.image.type() != CV_8UC1 || face.shape.rows() != ibug68::kNumPoints) continue;
    labelled.push_back(&face);
    sizes.push_back(ibug68::inter_ocular_distance(face.shape));
  }
  if (labelled.empty()) return {};
  std::vector<double> sorted = sizes;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double median = sorted[sorted.size() / 2];
  std::vector<const LabelledImage*> near_median;
  for (size_t i = 0; i < labelled.size(); ++i)
    if (sizes[i] * options.size_ratio >= median && sizes[i] <= median * options.size_ratio)
      near_median.push_back(labelled[i]);
  if (static_cast<int>(near_median.size()) <= options.max_faces) return near_median;
  std::vector<const LabelledImage*> taken;
  for (int k = 0; k < options.max_faces; ++k)
    taken.push_back(near_median[static_cast<size_t>(k) * near_median.size() / options.max_faces]);
  return taken;
}

// The patch around (x, y), its mean taken out and scaled by its contrast (plus one grey level,
// so that a flat patch stays small), added into `sum`; flipped left to right when asked.
void add_patch(const cv::Mat& image, double x, double y, bool flip, cv::Mat& sum) {
  cv::Mat patch;
  cv::getRectSubPix(image, sum.size(), cv::Point2f(static_cast<float>(x), static_cast<float>(y)), patch, CV_32F);
  if (flip) cv::flip(patch, patch, 1);
  cv::Scalar mean, sd;
  cv::meanStdDev(patch, mean, sd);
  sum += (patch - mean[0]) / (sd[0] + 1.0);
}

// The parabola's vertex through three equally spaced costs around the smallest, in steps from
// the middle one (0 when they are flat).
double parabola_vertex(double before, double at, double after) {
  const double curvature = before - 2.0 * at + after;
  return curvature > 0.0 ? 0.5 * (before - after) / curvature : 0.0;
}

}  // namespace

void LabelOffsetOptions::validate() const {
  if (patch_radius < 2 || patch_radius > 50) throw Error("label offset: patch_radius must be in [2, 50]");
  if (!(max_offset > 0.0 && max_offset <= 10.0)) throw Error("label offset: max_offset must be in (0, 10] pixels");
  if (!(step > 0.0 && step <= max_offset)) throw Error("label offset: step must be in (0, max_offset]");
  if (max_faces < 1) throw Error("label offset: max_faces must be >= 1");
  if (min_faces < 1 || min_faces > max_faces) throw Error("label offset: min_faces must be in [1, max_faces]");
  if (!(size_ratio >= 1.0)) throw Error("label offset: size_ratio must be >= 1");
}

LabelOffsetEstimate measure_label_x_offset(const std::vector<LabelledImage>& faces, const LabelOffsetOptions& options) {
  options.validate();
  const std::vector<const LabelledImage*> used = usable_faces(faces, options);
  if (static_cast<int>(used.size()) < options.min_faces) return {};

  const int steps = static_cast<int>(std::floor(options.max_offset / options.step + 1e-9));
  const int offsets = 2 * steps + 1;
  const int side = 2 * options.patch_radius + 1;
  const auto& mirror_of = ibug68::mirror_index();
  // Each point's costs, scaled by its smallest, summed in point order afterwards (the same
  // estimate whatever the threads).
  std::vector<std::vector<double>> scaled(ibug68::kNumPoints, std::vector<double>(offsets));
#pragma omp parallel for schedule(dynamic)
  for (int point = 0; point < ibug68::kNumPoints; ++point) {
    cv::Mat photos = cv::Mat::zeros(side, side, CV_32F);
    std::vector<cv::Mat> mirrored(offsets);
    for (auto& m : mirrored) m = cv::Mat::zeros(side, side, CV_32F);
    const int other = mirror_of[point];
    for (const LabelledImage* face : used) {
      add_patch(face->image, face->shape(point, 0), face->shape(point, 1), false, photos);
      // The mirrored photo's patch at its point `point`, the label moved by twice the offset:
      // the photo's own patch at point `other`, moved the other way and flipped.
      for (int k = 0; k < offsets; ++k) {
        const double offset = (k - steps) * options.step;
        add_patch(face->image, face->shape(other, 0) - 2.0 * offset, face->shape(other, 1), true, mirrored[k]);
      }
    }
    std::vector<double>& cost = scaled[point];
    for (int k = 0; k < offsets; ++k) cost[k] = cv::norm(photos, mirrored[k], cv::NORM_L2SQR);
    const double smallest = std::max(*std::min_element(cost.begin(), cost.end()), 1e-12);
    for (double& c : cost) c /= smallest;
  }
  std::vector<double> total(offsets, 0.0);
  for (const auto& cost : scaled)
    for (int k = 0; k < offsets; ++k) total[k] += cost[k];

  const int best = static_cast<int>(std::min_element(total.begin(), total.end()) - total.begin());
  LabelOffsetEstimate estimate;
  estimate.faces = static_cast<int>(used.size());
  estimate.inside_range = best > 0 && best < offsets - 1;
  const double refined = estimate.inside_range ? parabola_vertex(total[best - 1], total[best], total[best + 1]) : 0.0;
  estimate.x_offset = (best - steps + refined) * options.step;
  return estimate;
}

}  // namespace facetrack
