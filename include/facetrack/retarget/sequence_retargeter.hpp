#pragma once
// Retargeting a tracked sequence as it arrives (ft-track --avatar, ft-retarget, live output).
// The user's key shapes need the user's neutral face K0, which is calibrated on the sequence
// itself (neutral_calibration.hpp), in one of two ways:
// - Offline (a file: ft-retarget, ft-track --video): the frames of the first
//   neutral.search_seconds are held back, K0 is calibrated on them, and from then on every frame
//   is retargeted as soon as it is pushed. Every frame is retargeted with the final K0.
// - Live (a camera, a stream that drives an application): coefficients from the first tracked
//   frame on, with a provisional K0 made from that frame; while the calibration window lasts,
//   K0 is refined from the frames seen so far (in the background, without holding frames back),
//   and the refined key shapes take over as they are ready. recalibrate() starts a new window
//   (the user asks for it, e.g. after someone else sat down).
// Either way the landmarks are first smoothed over time as far as their measured noise needs
// (landmark_smoothing.hpp; offline with a look-ahead of smoothing.radius frames, live with
// live_smoothing_radius, none by default). A program that tracks and animates in one pass pushes
// each tracked frame and writes out whatever comes back.

#include <future>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "facetrack/core/tracking_csv.hpp"
#include "facetrack/retarget/animation_prior.hpp"
#include "facetrack/retarget/avatar.hpp"
#include "facetrack/retarget/key_shapes.hpp"
#include "facetrack/retarget/landmark_model_3d.hpp"
#include "facetrack/retarget/landmark_smoothing.hpp"
#include "facetrack/retarget/neutral_calibration.hpp"
#include "facetrack/retarget/retargeter.hpp"

namespace facetrack {

enum class CalibrationMode {
  Offline,  // hold the calibration window back, then retarget it and the rest with the final K0
  Live,     // coefficients from the first tracked frame; K0 refined while the window lasts
};

struct SequenceRetargetOptions {
  RetargetOptions retarget;
  CalibrationMode mode = CalibrationMode::Offline;
  // The neutral frame: this frame number when >= 0 (then K0 is that frame alone, not
  // calibrated), else calibrated automatically on the frames of the first
  // neutral.search_seconds (choose_neutral_frame picks the candidates and the first K0).
  int neutral_frame = -1;
  NeutralFrameOptions neutral;
  NeutralCalibrationOptions calibration;
  LandmarkFitOptions landmark_fit;
  // K0 = the neutral frame's tracked landmarks lifted to 3D by the fitted model's depth
  // (lift_to_3d), rather than the model fit itself: the tracker's own way of placing the points
  // on this face then cancels out instead of showing as a constant expression. false: the fit.
  bool neutral_from_image = true;
  // How the avatar's blendshapes become the user's key shapes (key_shapes.hpp).
  KeyShapeOptions key_shapes;
  // true: key_shapes.expressions is chosen for the avatar: Displacement when the avatar's landmark
  // neutral is a face of the 3D landmark model's family in the model's units (distance_from_model:
  // residual at most max_model_distance, scale within 10% of 1; the ICT avatar with its ICT model
  // is at 0), so that, as in that linear model, every identity makes the same expression
  // displacements; deformation transfer, the paper's way, for any other avatar (a stylised
  // face's displacements are not a person's, nor in the person's units). The report says which
  // (calibration_report()).
  bool choose_expression_transfer = true;
  double max_model_distance = 0.025;
  // The landmarks are smoothed over time before they are retargeted (landmark_smoothing.hpp);
  // offline, with smoothing.radius frames of look-ahead.
  LandmarkSmoothingOptions smoothing;
  // CalibrationMode::Live (with a given neutral frame too): the look-ahead instead, frames (0:
  // none, each frame's coefficients as it is tracked; each frame adds its duration to the latency).
  int live_smoothing_radius = 0;
  // Live: the calibration window, seconds from the first tracked frame (offline, it is
  // neutral.search_seconds). Shorter than the offline one: every refinement recalibrates on all
  // the window's frames so far, in the background of a live session.
  double live_window_seconds = 5.0;
  // Live: refine K0 every this many seconds of the window.
  double refine_seconds = 0.5;
  // Live: refine K0 on a background thread (the frames never wait for it). false: in the calling
  // thread, at the frame that triggers it (reproducible, for tests).
  bool refine_in_background = true;

  void validate() const;  // throws Error
};

struct SequenceRetargetStatistics {
  int frames = 0;          // pushed
  int retargeted = 0;      // with coefficients
  int failed_solves = 0;   // tracked, but the solve failed (coefficients NaN)
  int calibrations = 0;    // K0 made or refined
  double rms_error = 0.0;  // mean reprojection RMS over the retargeted frames, pixels
};

// options.key_shapes with its expressions chosen for the avatar when
// options.choose_expression_transfer (above); `distance`, when given, receives the avatar's
// distance_from_model (when measured).
KeyShapeOptions key_shape_options_for(const SequenceRetargetOptions& options, const Avatar& avatar,
                                      const LandmarkModel3D& landmark_model, ModelDistance* distance = nullptr);

class SequenceRetargeter {
 public:
  // Only the avatar's 68 landmark vertices and its blendshapes there are kept (the avatar need
  // not outlive this). An empty prior means no prior (prior_weight is then taken as 0).
  SequenceRetargeter(const Avatar& avatar, LandmarkModel3D landmark_model, AnimationPrior prior,
                     SequenceRetargetOptions options = {});
  ~SequenceRetargeter();
  SequenceRetargeter(SequenceRetargeter&&) noexcept = default;
  SequenceRetargeter& operator=(SequenceRetargeter&&) noexcept = default;

  // Adds the next frame (frame numbers increasing). Returns the frames now ready, in order
  // (offline, the calibration window is held back, and each frame waits for the smoothing's
  // look-ahead),
  // with one coefficient per avatar blendshape (NaN when the solve failed; none for a frame
  // that was not tracked) and the pose replaced by the retargeter's.
  std::vector<FrameResult> push(FrameResult frame);
  // The end of the sequence: the frames still held back. Throws Error when the neutral frame
  // could not be found (a given neutral_frame that never came or was not tracked, or no
  // tracked frame at all).
  std::vector<FrameResult> finish();
  // Starts a new calibration window at the next tracked frame (Live: the current key shapes
  // stay until the new window refines them; Offline: the same, nothing is held back again).
  void recalibrate();

  // How K0 was made, for the log; empty until it is.
  std::string calibration_report() const { return report_.empty() ? report_ : report_ + transfer_report_; }
  // The frame the first K0 came from (the given neutral frame, or the first candidate); set once
  // the key shapes are made.
  const std::optional<NeutralFrameChoice>& neutral() const { return neutral_; }
  const std::vector<std::string>& blendshape_names() const { return names_; }
  // The solved blendshapes (the others are written as 0); valid once neutral() is set.
  int num_solved() const;
  const SequenceRetargetStatistics& statistics() const { return statistics_; }

 private:
  bool window_over(const FrameResult& latest) const;
  std::vector<FrameResult> process(SmoothedFrame frame);
  void start_offline();
  void start_live(const SmoothedFrame& first);
  void collect_candidate(const SmoothedFrame& frame, const RetargetResult& result);
  void refine_live(bool final_refinement);
  void apply_refinement(NeutralCalibration calibration, bool final_refinement);
  void take_finished_refinement();
  void use_neutral(const Points3D& neutral);
  FrameResult retarget(SmoothedFrame frame);
  std::vector<FrameResult> release_held();

  std::vector<std::string> names_;
  Avatar landmark_avatar_;  // the avatar reduced to its 68 landmark vertices
  LandmarkModel3D landmark_model_;
  AnimationPrior prior_;
  SequenceRetargetOptions options_;
  LandmarkSmoother smoother_;
  std::vector<SmoothedFrame> held_;
  bool held_tracked_ = false;  // some held frame has a face
  std::optional<NeutralFrameChoice> neutral_;
  std::unique_ptr<Retargeter> retargeter_;
  SequenceRetargetStatistics statistics_;
  std::string report_;
  std::string transfer_report_;  // how the key shapes are made, when chosen for the avatar
  // The calibration window (Live, or after recalibrate()).
  bool calibrating_ = false;
  double window_start_ = 0.0;
  double last_refine_ = 0.0;
  std::vector<FrameResult> candidates_;
  std::vector<double> candidate_confidences_;
  std::future<NeutralCalibration> refinement_;
  bool refinement_is_final_ = false;
};

}  // namespace facetrack
