#pragma once
// A learned last correction of a still-image fit from what the patch experts see around its
// landmarks (after the discriminative response map fitting of Asthana et al., CVPR 2013).
//
// The Gauss-Newton fit reduces each landmark's response map to a Gaussian (eq. 5) and lets the
// shape prior weigh them. A regression from all the maps together to every landmark's remaining
// offset can learn what that reduction loses: a jaw point's map that runs along the contour, an
// inner lip's with two peaks, one landmark's map read with its neighbours'. The features are the
// still-image experts' calibrated maps at one scale, each a window x window grid about the fitted
// landmark, normalised to sum 1; the output, a ridge regression's (response_map_regressor_training.hpp),
// is each landmark's offset in that scale's reference frame. On the dev split, the fit-split
// model's photo and mirrored fits each corrected before they are averaged: 3.20% -> 3.15% mean NME
// (docs/results.md, "The response maps' regression after the fit").

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>

#include "facetrack/core/geometry.hpp"
#include "facetrack/core/section_tag.hpp"
#include "facetrack/models/shape_model.hpp"
#include "facetrack/patches/patch_experts.hpp"

namespace facetrack {

class ModelFile;

// The regressor's input at a fit: every landmark's response map at one patch scale (row-major,
// landmark after landmark), and the image-to-frame similarity of that scale's reference frame,
// which its outputs are offsets in.
struct ResponseMapFeatures {
  Eigen::VectorXf values;
  SimilarityTransform image_to_frame;
};

// The features at landmarks `shape` of the 8-bit grey `gray`: the face warped into scale
// `scale`'s reference frame by the similarity of the shape model's mean to `shape`, as the fitter
// warps it, and each map a window x window grid of `experts` centred on the landmark there.
ResponseMapFeatures response_map_features(const cv::Mat& gray, const Shape2D& shape, const PatchExperts& experts,
                                          const ShapeModel& shape_model, int scale, int window);

// Whether a fit is corrected by a model's response maps' regressor (ImageAligner, the tracker's
// fit after a detection; nothing happens when the model has none).
struct ResponseMapStepOptions {
  bool enabled = true;
  void validate() const {}  // every value is valid
};

class ResponseMapRegressor {
 public:
  // Empty: correct() is not to be called.
  ResponseMapRegressor() = default;
  // `weights`: (num_features(points, window) + 1) x (2 x points), the last row the bias; an
  // output row of the product is the offsets (x0, y0, x1, y1, ...) in frame pixels. Always-on
  // checks for the sizes.
  ResponseMapRegressor(int scale, int window, Eigen::MatrixXf weights, int training_fits = 0);

  bool empty() const { return weights_.size() == 0; }
  int scale() const { return scale_; }
  int window() const { return window_; }
  int num_points() const { return static_cast<int>(weights_.cols()) / 2; }
  int training_fits() const { return training_fits_; }
  const Eigen::MatrixXf& weights() const { return weights_; }
  static int num_features(int points, int window) { return points * window * window; }

  // The regressed offsets of landmarks `shape` (frame pixels, x0 y0 x1 y1 ...) from their features.
  Eigen::VectorXf offsets(const ResponseMapFeatures& features) const;
  // `shape` moved by its regressed offsets, mapped back into the image. `experts` and
  // `shape_model` must be those it was trained with (the model's still-image experts and its
  // shape model).
  Shape2D correct(const cv::Mat& gray, const Shape2D& shape, const PatchExperts& experts,
                  const ShapeModel& shape_model) const;

  static constexpr SectionTag kSectionTag = make_tag("RMRG");
  static constexpr std::uint32_t kSectionVersion = 1;
  void write(ModelFile& file) const;
  // Throws Error if missing or malformed.
  static ResponseMapRegressor read(const ModelFile& file);

 private:
  int scale_ = 0;
  int window_ = 0;
  Eigen::MatrixXf weights_;
  int training_fits_ = 0;
};

}  // namespace facetrack
