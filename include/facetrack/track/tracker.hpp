#pragma once
// The per-video tracker: detect the face, fit it, then follow it from frame to frame with a
// cheap fit that starts from the previous one, check every fit, and re-detect when the face is
// lost. All per-video state lives here; the models it reads are immutable.

#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "facetrack/core/tracking_csv.hpp"
#include "facetrack/fit/fine_texture_step.hpp"
#include "facetrack/fit/fitter.hpp"
#include "facetrack/track/face_detector.hpp"
#include "facetrack/track/face_model.hpp"
#include "facetrack/track/head_pose.hpp"
#include "facetrack/track/profile_views.hpp"

namespace facetrack {

struct TrackerOptions {
  // The fit after a detection: the still-image fit (FitOptions' defaults but the prior's weight:
  // the learned texture step at w = 0.4 when the model has a texture regressor), from the start
  // regressor's estimate, with the model's still-image patch experts
  // (FaceModel::still_image_patches). It starts from a box as a still-image fit does, so it is
  // made as one. Moving-photo clips of unseen faces: 95.7% -> 96.9% of frames within 8% (200 x
  // 30 frames; five other kinds of clip 0.8-2.1 points higher, the lower face hidden too),
  // against the paper's project-out step at w = 0.6 that the frame-to-frame fits keep; the demo video's jitter, blinks and jaw do not
  // move, as it is detected three times (docs/results.md, "The detection fit as a still-image
  // fit, and hard cuts"). The frame-to-frame fits keep the tracker's two-channel experts, which
  // cost a fraction and jitter less. Its shape prior stays at weight 2 where still images take
  // 1.5: on the clips whose chin is hidden behind a wall 1.5 lost 93.4% -> 92.5% of the frames
  // within 8% and raised the tracked NME 4.34% -> 4.57% (docs/results.md, "The shape prior's
  // weight after the fine texture step").
  FitOptions detection_fit = [] {
    FitOptions o;
    o.prior_weight = 2.0;
    return o;
  }();
  // And the fine texture step after it (FineTextureStep), as on still images, when the model has
  // its regressor: on the fit of the box chosen and accepted by the fit's own confidence (the step
  // moves a fit at a false box somewhere it is surer of). Moving-photo clips of unseen faces, five
  // kinds: the tracked NME lower on every one (by 0.02-0.05 points), the share within 8% from
  // -0.48 to +0.81 points (docs/results.md, "A second, finer texture step").
  FineTextureStepOptions detection_fine_texture_step;
  // Then the model's response maps' regressor (FaceModel::response_map_regressor), as on still
  // images; the frames after start from the corrected landmarks.
  ResponseMapStepOptions detection_response_map_step;
  // The fit from the previous frame: the face is close, so the finest scale with a small window.
  // No pose-only step: the start is the previous fit moved by the last frame's motion, and the
  // two full steps correct the pose with the shape. With a pose-only step first, on the demo
  // video and its four harder versions the jitter was higher (median 0.242% against 0.237% on
  // the demo, up to 0.252% against 0.244%), as many frames were tracked and the whole tracking
  // took a third more time (docs/results.md, "Speed", third pass).
  // Its texture is the eye and lip texture (clm+aam) with the paper's weight w = 0.6 and its
  // project-out step, which on video lowers the jitter and lets the eyelids follow blinks: the
  // learned step, best on still images, follows a video's lids and lips less (docs/results.md,
  // "Video tracking" and "The learned texture step"). On moving-photo clips of unseen faces a
  // lighter texture fitted better against the model's mean texture (94.4% of frames within 8%
  // at w = 0.3 against 92.2%) but followed fewer blinks and jittered more on the demo video
  // ("Still-image patch experts"); against the face's own texture (own_texture_weight) w = 0.6
  // gains as much without those costs.
  FitOptions tracking_fit = [] {
    FitOptions o;
    o.method = FitMethod::ClmAam;
    o.texture_descent = TextureDescent::ProjectOut;
    o.texture_weight = 0.6;
    o.windows = {7};
    o.rigid_iterations = 0;
    o.iterations = 2;
    // The paper's prior weight, not the stronger still-image default, which damps the eyelids
    // of a video (docs/results.md, "Video tracking").
    o.prior_weight = 1.0;
    return o;
  }();
  FaceDetectorOptions detector;
  // A fit whose confidence (mean calibrated patch probability, FitResult::confidence) is below
  // this is a lost face. 0.01 rather than the earlier 0.015: of the dev photos' tracked frames
  // within 8%, 0.015 dropped 6.7% and 0.01 1.6%, while fits left on a face that was taken away
  // (inpainted) pass either in 2% of frames (docs/results.md, "Tracker validation").
  double min_confidence = 0.01;
  // While lost, run the detector every this many frames (1: every frame).
  int redetect_interval = 1;
  // While the face stays lost, the whole-image search is complete (the upright cascades, and the
  // fallback searches where no upright fit is sure: fit_detected_face) on each of the first
  // complete_searches_after_loss searches after the loss and then on every
  // complete_search_interval-th, and the frontal cascade's alone in between
  // (FaceSearch::FrontalOnly). On a frame without a face a complete search costs 150-250 ms of a
  // core at 360 x 288 and the frontal cascade's 16-40 ms: over 100 frames without a face the
  // tracker spends 17-106 ms a frame instead of 45-250. The first searches stay complete because a
  // face that is there but hard (turned, tilted, half hidden) is usually found by them or soon:
  // moving clips of the dev photos with the lower face behind a wall lose as few frames as with
  // every search complete, where complete searches every 4th frame only lost 46 more of 3,600
  // (docs/results.md, "Doubted boxes"). A frontal face that comes back is found as soon either
  // way. Interval 1: every search complete.
  int complete_search_interval = 4;
  int complete_searches_after_loss = 8;
  // A lost face is searched for near where it was last seen first (FaceDetector::detect_near:
  // its landmarks' box grown by its size on each side, faces of half to twice its size), and
  // only when that finds no face the fit accepts, in the whole image (fit_detected_face: the
  // upright boxes first, the fallback searches' when no upright fit is sure of a face). A
  // whole-image search is about 40 ms of a core at 360 x 288 where the frontal cascade finds the
  // face, and 150-240 ms on a frame without one, where every search runs; most losses in a video
  // are a face still there (a blink, a fast turn, a hand), found again in the crop for a tenth of
  // the first.
  bool local_redetection = true;
  // Start each frame from the previous fit moved by the last frame's motion (constant velocity).
  bool motion_prediction = true;
  // Profile views (when the model has them and there is a mean 3D head for the head pose): the
  // tracking fit uses the profile experts of the side the head is turned to once the yaw of the
  // previous frame is beyond profile_enter_degrees, and goes back to the frontal ones below
  // profile_leave_degrees. The fit after a detection uses the frontal experts, also from a box of
  // the detector's profile cascade (the head pose is not known before that fit); with
  // detection_profile_refit, a detection fit whose head is turned beyond profile_enter_degrees is
  // then fitted again, from where it ended, with that side's profile experts and the detection
  // fit's options, as a still image's is (refit_turned_head, profile_views.hpp). A turned face's
  // frontal fit can end wrong where the frame-to-frame fits do not mend it: without the refit, one
  // of 60 moving-photo clips of unseen faces (afw_4573422380_2, turned 29 degrees) was tracked at
  // 10-11% of the inter-ocular distance in every frame, which the still image's refit of its first
  // frame puts at 4.6%; with it, 95.00% -> 96.67% of those clips' frames within 8%
  // (docs/results.md, "The profile refit after a detection").
  bool profile_views = true;
  bool detection_profile_refit = true;
  double profile_enter_degrees = 25.0;
  double profile_leave_degrees = 17.5;
  // Every accepted fit's landmarks refined by the model's landmark refiner (when it has one):
  // the frame's shape and head pose are the refined ones; the next frame still starts from the
  // fit's own parameters. Off by default: on the demo video the trees made the landmarks less
  // steady and the tracker slower (docs/results.md, "Refinement after the fit").
  RefinementOptions refinement{false};
  // The frame-to-frame fits' texture template: the eye and lip texture whose residual the
  // project-out step minimises (A0 of eq. 8) moved this far, in [0, 1], from the texture model's
  // mean towards this face's own texture. The model's mean is the training faces' average: on a
  // face it was not trained on it pulls the landmarks to where those faces' eyes and lips would
  // be, and the tracked points drift from the detection fit (moving-photo clips of unseen faces,
  // 200 x 30 frames: 92.2% of frames within 8% with 0, 94.5% with 0.75, 94.7% with 1; the demo
  // video's jawOpen follows the lips a little less: r 0.933, 0.917, 0.902; docs/results.md,
  // "The face's own texture"). The appearance modes projected out stay the model's; the fit
  // after a detection keeps the model's mean.
  double own_texture_weight = 0.75;
  // The own texture is sampled at each fit after a detection, then every
  // own_texture_update_interval tracked frames moved this far towards the frame's texture at
  // its fit (0: kept from the detection). So the template follows the face's usual look: one
  // fixed at a single frame's eyes and mouth resists the lids (the demo video's tracked lid
  // closures fall from 64 to 57 with a fixed one, stay at 63-64 with 0.1).
  double own_texture_update = 0.1;
  int own_texture_update_interval = 10;
  // A hard cut (an edited video, a switch of cameras): a frame whose 32 x 32 thumbnail
  // correlates with the previous frame's by less than this (zero-mean normalised correlation)
  // starts a new shot. The tracker then forgets the face, as reset() does, and looks for one in
  // the whole image at once, not from the last fit nor near where the last face was: in a photo
  // of several people that search found another person. Consecutive frames of the demo video
  // and its harder versions correlate by at least 0.83 (median 0.9995), of moving-photo clips by
  // at least 0.73; the cuts between the dev photos' clips by at most 0.64 (99% under 0.57,
  // median 0.06: 193 of 199 taken as cuts). A frame without contrast (blank) is never a cut: a
  // face that returns after one is looked for where it was. Moving-photo clips with hard cuts:
  // 95.8% -> 96.8% of frames within 8%, as many as with a fresh tracker for each clip
  // (docs/results.md, the same section). 0: no cut detection.
  double cut_correlation = 0.5;

  void validate() const;  // throws Error
};

enum class TrackStatus {
  Tracked,     // followed from the previous frame
  Redetected,  // found by the detector in this frame (first frame, or after a loss)
  Lost,        // no face this frame
};
const char* to_string(TrackStatus status);

struct TrackedFrame {
  TrackStatus status = TrackStatus::Lost;
  std::string reason;  // why, in a few words ("low confidence 0.01", "no face detected", ...)
  double confidence = 0.0;
  // The fit's texture residual (FitResult::texture_cost: Q_aam at its last texture step; 0
  // without the texture term), against the template of the fitter it came from.
  double texture_cost = 0.0;
  Shape2D shape;  // 68 x 2, empty when lost (refined when the tracker refines)
  ShapeParameters params;
  std::optional<WeakPerspectivePose> head_pose;  // empty when lost or without a mean 3D head
  FaceView view = FaceView::Frontal;             // the patch experts this frame was fitted with
  bool success() const { return status != TrackStatus::Lost; }
};

// The tracking-CSV row of a tracked frame (landmarks and head pose on success, empty otherwise).
FrameResult to_frame_result(const TrackedFrame& tracked, int frame, double timestamp);

struct TrackerStatistics {
  int frames = 0;
  int tracked = 0;             // frames with a face (Tracked or Redetected)
  int redetections = 0;        // detector successes after the first
  int local_redetections = 0;  // of those, found near the lost face (TrackerOptions::local_redetection)
  int profile_frames = 0;      // frames fitted with a profile view
  int detector_runs = 0;
  int complete_searches = 0;  // whole-image searches that ran every search (complete_search_interval)
  int cuts = 0;               // frames taken as a hard cut (TrackerOptions::cut_correlation)
};

class Tracker {
 public:
  // `model` must outlive the tracker. The head pose (and so the profile views' yaw) comes from
  // `head_pose`, or when that is empty from the model's mean head; with neither, frames have no
  // head pose and the frontal patch experts only.
  Tracker(const FaceModel& model, TrackerOptions options = {}, HeadPoseEstimator head_pose = {});
  ~Tracker();
  Tracker(Tracker&&) noexcept;

  // Tracks one frame (8-bit grey; consecutive frames of one video).
  TrackedFrame track(const cv::Mat& gray);
  // Forgets the face: the next frame starts with a detection.
  void reset();

  const TrackerStatistics& statistics() const { return statistics_; }
  const TrackerOptions& options() const { return options_; }

 private:
  TrackedFrame accept(const cv::Mat& gray, const FitResult& fit, TrackStatus status, FaceView view);
  // An accepted detection fit finished: the fine texture step, then the response maps' regressor
  // (its parameters projected from the corrected landmarks, so the next frame starts there).
  FitResult finish_detection_fit(const cv::Mat& gray, const FitResult& fit) const;
  const Fitter& tracking_fitter(FaceView view) const;
  TrackedFrame lose(std::string reason);
  bool is_cut(const cv::Mat& gray);
  TrackedFrame redetect(const cv::Mat& gray, const std::string& why_lost);
  std::optional<ViewedFit> fit_near_detection(const cv::Mat& gray, const std::vector<FaceDetection>& detections) const;
  // The fit from a detection box (the still-image fit from the start regressor's estimate, and
  // for a turned head the profile refit, refit_turned_head). Its confidence chooses the box and
  // accepts the face; the fine texture step follows only then.
  ViewedFit detection_fit(const cv::Mat& gray, const FaceDetection& detection) const;
  Eigen::VectorXf texture_at(const cv::Mat& gray, const FitResult& fit) const;
  void update_texture_template(const cv::Mat& gray, const FitResult& fit, TrackStatus status);

  const FaceModel* model_;
  TrackerOptions options_;
  HeadPoseEstimator head_pose_;
  std::unique_ptr<Fitter> detection_fitter_, tracking_fitter_;
  FineTextureStep detection_fine_step_;  // after detection_fitter_; inactive without its regressor
  // The model's, after detection_fine_step_; null when not correcting.
  const ResponseMapRegressor* detection_response_maps_ = nullptr;
  std::unique_ptr<Fitter> positive_yaw_fitter_, negative_yaw_fitter_;  // set when profile views are used
  // The profile refit after a detection (TrackerOptions::detection_profile_refit); null without.
  std::unique_ptr<Fitter> detection_positive_yaw_fitter_, detection_negative_yaw_fitter_;
  std::unique_ptr<FaceDetector> detector_;
  bool uses_own_texture_ = false;             // own_texture_weight > 0 and a project-out texture term
  const LandmarkRefiner* refiner_ = nullptr;  // the model's; null when not refining
  // The state of the video.
  bool has_face_ = false;
  FaceView view_ = FaceView::Frontal;  // for the next tracking fit
  ShapeParameters previous_, before_previous_;
  bool has_velocity_ = false;
  int frames_since_detection_attempt_ = 0;
  int lost_searches_ = 0;                // whole-image searches since the face was last accepted (or reset)
  std::optional<cv::Rect2d> last_face_;  // the landmarks' box of the last frame with a face
  Eigen::VectorXf own_texture_;          // this face's texture before the blend (empty before a detection)
  int frames_since_template_update_ = 0;
  // The last frame's thumbnail (frame_thumbnail in tracker.cpp); empty before the first frame and
  // after a frame without contrast.
  Eigen::VectorXf previous_thumbnail_;
  TrackerStatistics statistics_;
};

}  // namespace facetrack
