#pragma once
// Landmarks in a still image: detect the face, place the mean shape in the box, fit (the profile
// views' experts for a turned head, then the fine texture step when the model has its regressor),
// refine the fit's landmarks (when the model has a landmark refiner), and average the fit with the
// mirrored photo's.

#include <memory>
#include <opencv2/core.hpp>

#include "facetrack/fit/fine_texture_step.hpp"
#include "facetrack/fit/fitter.hpp"
#include "facetrack/track/face_detector.hpp"
#include "facetrack/track/face_model.hpp"
#include "facetrack/track/head_pose.hpp"
#include "facetrack/track/profile_views.hpp"

namespace facetrack {

struct ImageAlignment {
  bool found = false;  // false: no face detected (fit is then empty)
  FaceDetection detection;
  // The fit; with a landmark refiner, fit.shape is the refined landmarks and fitted_shape the
  // fit's own, finished by the fine texture step and the response maps' regressor (fit.params
  // stay the fit's, before that regressor).
  FitResult fit;
  Shape2D fitted_shape;
  bool refined = false;
  FaceView view = FaceView::Frontal;  // the patch experts of the final fit
  // align(): the boxes fitted to choose this one, and those fits' time (the rest of align()'s
  // time is the detector's).
  int boxes_fitted = 0;
  double fit_seconds = 0.0;
  // align() with the mirrored fit (MirroredFitOptions): whether fit.shape is the mean of the
  // photo's fit and the mirrored photo's (mirrored back), and the latter's shape (empty when not
  // fitted). fit.params, fit.confidence and fitted_shape stay the photo's own fit's.
  bool mirrored_fit_averaged = false;
  Shape2D mirrored_fit_shape;
};

// The still image fitted a second time, flipped left to right from the flipped detection box, and
// the two fits averaged: a fit's error is partly the fitter's own, which the flipped photo does
// not share (each face and its mirror image are alike to the model, trained on both). The
// mirrored fit is mirrored back with the model's labels' x offset (FaceModel::label_x_offset).
// Only for 68-point models (the mirror relabels iBUG-68's points). On the dev split with the
// fit-split model: 3.43% -> 3.36% mean NME for one more fit per photo (docs/results.md, "The
// labels' offset under mirroring").
struct MirroredFitOptions {
  bool enabled = true;
  // The two fits are averaged only where their landmarks are on average within this fraction of
  // the photo's fit's inter-ocular distance of each other; farther apart, one of them has gone
  // elsewhere and the photo's own fit is kept.
  double max_disagreement = 0.10;

  void validate() const;  // throws Error: max_disagreement must be > 0
};

// The second pass of a still-image fit for a turned head: when the model has profile views and
// there is a mean 3D head, a frontal fit whose head pose is turned beyond min_yaw_degrees is
// fitted again, from where it ended, with that side's profile experts, and the refit kept when it
// is at least as confident (refit_turned_head, profile_views.hpp).
struct ProfileRefitOptions {
  bool enabled = true;
  // The head pose's mean 3D head; empty: the model's (without one there is no second pass).
  HeadPoseEstimator head_pose;
  double min_yaw_degrees = 25.0;

  void validate() const;  // throws Error: min_yaw_degrees must be in (0, 90)
};

class ImageAligner {
 public:
  // `model` must outlive the aligner.
  explicit ImageAligner(const FaceModel& model, FitOptions fit_options = {}, FaceDetectorOptions detector_options = {},
                        ProfileRefitOptions profile_refit = {}, RefinementOptions refinement = {},
                        MirroredFitOptions mirrored_fit = {}, FineTextureStepOptions fine_texture_step = {},
                        ResponseMapStepOptions response_map_step = {});

  // The face of an 8-bit grey image: the fit from the first of the detector's boxes that is sure
  // of a face, the largest upright box first (fit_detected_face, face_detector.hpp), averaged with
  // the mirrored photo's fit (MirroredFitOptions). Not found when no box was found or kept.
  ImageAlignment align(const cv::Mat& gray);
  // Fits from a given detection box (for comparisons on the same detections), always found: the
  // fit, finished as align() finishes the fit of the box it chose.
  ImageAlignment align_in_box(const cv::Mat& gray, const FaceDetection& detection) const;

  FaceDetector& detector() { return detector_; }

 private:
  // The fit of one box (and of a turned head, the profile view's): its confidence chooses the box.
  ImageAlignment fit_in_box(const cv::Mat& gray, const FaceDetection& detection) const;
  // The chosen fit finished: the fine texture step, the response maps' regressor, then the
  // landmark refiner (each when the model has it). Not done for every box fitted, as the step
  // moves a fit at a false box to where it is surer (a nose boxed as a face: confidence 0.011 ->
  // 0.015 with the shipped model), which would keep boxes the fit's own confidence doubts.
  void finish_fit(const cv::Mat& gray, ImageAlignment& alignment) const;
  // The mirrored fit of `alignment`'s box, and the two averaged when they agree.
  void add_mirrored_fit(const cv::Mat& gray, ImageAlignment& alignment) const;

  const FaceModel& model_;
  Fitter fitter_;
  FineTextureStep fine_texture_step_;  // inactive without the model's fine texture regressor
  FaceDetector detector_;
  ProfileRefitOptions profile_refit_;
  MirroredFitOptions mirrored_fit_;
  const ResponseMapRegressor* response_map_regressor_ = nullptr;  // the model's; null when not correcting
  const LandmarkRefiner* refiner_ = nullptr;                       // the model's; null when not refining
  std::unique_ptr<Fitter> positive_yaw_fitter_, negative_yaw_fitter_;
};

}  // namespace facetrack
