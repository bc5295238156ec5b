#pragma once
// Training the patch experts: positives at the labelled points, negatives at shifted points
// (near and far), in every training image and its mirror, warped into each reference scale;
// a linear SVM per landmark and scale (liblinear), then a logistic calibration on held-out
// images' response maps.

#include <functional>
#include <string>
#include <vector>

#include "facetrack/core/dataset.hpp"
#include "facetrack/core/landmarks.hpp"
#include "facetrack/models/shape_model.hpp"
#include "facetrack/patches/patch_experts.hpp"

namespace facetrack {

// Changes to the training faces' appearance, drawn afresh for every warped copy of a face: the
// experts then learn what a landmark looks like under lighting, focus, sensor noise and
// compression that the training photos do not show. Each strength is drawn uniformly between
// none and its maximum, so some copies stay close to the photo. Applied in the reference frame
// (grey levels 0-255), in the order a camera would: shading, gamma, blur, noise, JPEG.
struct PatchAugmentationOptions {
  // Warped copies of each training face and of its mirror, each with its own pose jitter and
  // appearance change (1: the face once).
  int copies = 1;
  // Side lighting: the frame multiplied by a linear ramp in a random direction, from 1 - s to
  // 1 + s across the frame, s up to this.
  double max_shading = 0.0;
  // Gamma drawn log-uniformly in [1 / max_gamma, max_gamma] (1: none).
  double max_gamma = 1.0;
  // Gaussian blur of sigma up to this many frame pixels.
  double max_blur = 0.0;
  // Gaussian noise of standard deviation up to this many grey levels.
  double max_noise = 0.0;
  // JPEG re-compression at a quality drawn in [min_jpeg_quality, 95] (0: none).
  int min_jpeg_quality = 0;

  // True when a copy can differ in appearance from the photo.
  bool changes_appearance() const;
  void validate() const;  // throws Error
};

struct PatchTrainingOptions {
  int patch_size = 11;
  // Feature channels (PatchChannel): 1 = grey levels only, 2 = grey levels and gradient
  // magnitude, 4-6 = those and the magnitude in 2-4 orientation bins.
  int channels = 2;
  // Reference scales, coarse to fine, as inter-ocular distances in frame pixels.
  std::vector<double> scales{25.0, 35.0, 50.0};
  // Negatives per landmark and image, in three rings around the labelled point (reference-frame
  // pixels at the scale): `close_negatives` 1.5..4 px away, which teach the expert to localise
  // to a pixel; `near_negatives` 4..10 px; `far_negatives` 10..20 px, which keep it from firing
  // on other features of the face.
  int close_negatives = 3;
  int near_negatives = 2;
  int far_negatives = 2;
  // Positives are jittered by up to this many pixels (the labels are not exact either).
  double positive_jitter = 0.5;
  // Each training face is warped into the frame with its pose perturbed by up to this relative
  // scale and this in-plane rotation (radians), uniformly, so that the experts also work while
  // the fitter has not found the pose exactly.
  double scale_jitter = 0.08;
  double rotation_jitter = 0.14;
  // SVM cost (liblinear's C).
  double svm_cost = 0.1;
  // Hidden units of nonlinear experts (PatchExpert::neurons), trained by Adam on the log-loss
  // of the same positives and negatives instead of the linear SVM; 0: linear experts. Each unit
  // costs a linear expert's correlations in every response map.
  int hidden_units = 0;
  // The nonlinear experts' passes over their training patches, and their weight decay.
  int neural_epochs = 25;
  double neural_weight_decay = 1e-4;
  // Fraction of the images held out to calibrate the logistic (not used to train the SVMs).
  double calibration_fraction = 0.1;
  PatchAugmentationOptions augmentation;
  Mirroring mirroring;  // also learn from the mirror of every training face
  unsigned seed = 1;

  void validate() const;  // throws Error
};

// `progress(stage, done, total)` (optional) reports the work as it goes.
PatchExperts train_patch_experts(const std::vector<LabelledImage>& images, const ShapeModel& shape_model,
                                 const PatchTrainingOptions& options = {},
                                 const std::function<void(const std::string&, int, int)>& progress = {});

}  // namespace facetrack
