#pragma once
// Retargeting a tracked sequence as it arrives (ft-track --avatar, ft-retarget): the user's key
// shapes need a neutral frame, which is chosen from the first seconds of the sequence, so the
// frames are held back until that choice is made; from then on every frame is retargeted as
// soon as it is pushed. A program that tracks and animates in one pass pushes each tracked
// frame and writes out whatever comes back.

#include <memory>
#include <optional>
#include <vector>

#include "facetrack/core/tracking_csv.hpp"
#include "facetrack/retarget/animation_prior.hpp"
#include "facetrack/retarget/avatar.hpp"
#include "facetrack/retarget/key_shapes.hpp"
#include "facetrack/retarget/landmark_model_3d.hpp"
#include "facetrack/retarget/retargeter.hpp"

namespace facetrack {

struct SequenceRetargetOptions {
  RetargetOptions retarget;
  // The neutral frame: this frame number when >= 0, else chosen automatically among the frames
  // of the first neutral.search_seconds (choose_neutral_frame).
  int neutral_frame = -1;
  NeutralFrameOptions neutral;
  LandmarkFitOptions landmark_fit;
  // K0 = the neutral frame's tracked landmarks lifted to 3D by the fitted model's depth
  // (lift_to_3d), rather than the model fit itself: the tracker's own way of placing the points
  // on this face then cancels out instead of showing as a constant expression. false: the fit.
  bool neutral_from_image = true;
  DeformationTransferOptions transfer;

  void validate() const;  // throws Error
};

struct SequenceRetargetStatistics {
  int frames = 0;          // pushed
  int retargeted = 0;      // with coefficients
  int failed_solves = 0;   // tracked, but the solve failed (coefficients NaN)
  double rms_error = 0.0;  // mean reprojection RMS over the retargeted frames, pixels
};

class SequenceRetargeter {
 public:
  // Only the avatar's 68 landmark vertices and its blendshapes there are kept (the avatar need
  // not outlive this). An empty prior means no prior (prior_weight is then taken as 0).
  SequenceRetargeter(const Avatar& avatar, LandmarkModel3D landmark_model, AnimationPrior prior,
                     SequenceRetargetOptions options = {});
  ~SequenceRetargeter();

  // Adds the next frame (frame numbers increasing). Returns the frames now ready, in order,
  // with one coefficient per avatar blendshape (NaN when the solve failed; none for a frame
  // that was not tracked) and the pose replaced by the retargeter's.
  std::vector<FrameResult> push(FrameResult frame);
  // The end of the sequence: the frames still held back. Throws Error when the neutral frame
  // could not be found (a given --neutral-frame that never came or was not tracked, or no
  // tracked frame at all).
  std::vector<FrameResult> finish();

  // Set once the key shapes are made.
  const std::optional<NeutralFrameChoice>& neutral() const { return neutral_; }
  const std::vector<std::string>& blendshape_names() const { return names_; }
  // The solved blendshapes (the others are written as 0); valid once neutral() is set.
  int num_solved() const;
  const SequenceRetargetStatistics& statistics() const { return statistics_; }

 private:
  bool ready_to_choose(const FrameResult& latest) const;
  void choose_neutral();
  FrameResult retarget(FrameResult frame);
  std::vector<FrameResult> release_held();

  std::vector<std::string> names_;
  Avatar landmark_avatar_;  // the avatar reduced to its 68 landmark vertices
  LandmarkModel3D landmark_model_;
  AnimationPrior prior_;
  SequenceRetargetOptions options_;
  std::vector<FrameResult> held_;
  bool held_tracked_ = false;  // some held frame has a face
  std::optional<NeutralFrameChoice> neutral_;
  std::unique_ptr<Retargeter> retargeter_;
  SequenceRetargetStatistics statistics_;
};

}  // namespace facetrack
