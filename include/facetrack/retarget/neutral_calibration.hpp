#pragma once
// The user's neutral face K0 from many frames (the calibration of the animation). One frame
// bakes its landmark noise and whatever expression it holds into every later frame's
// coefficients; so K0 is estimated from many confident, near-frontal frames, in 3D, each with
// its own head pose, with each frame's expression taken out rather than assuming that one of
// them is neutral. Starting from a first K0 (the best single frame, choose_neutral_frame, lifted
// to 3D), each round
//   1. makes the key shapes of the current K0 and retargets every candidate frame with them,
//      letting the coefficients go below 0 (a frame more neutral than K0 then says by how much);
//   2. keeps the least expressive share of the frames (their fitted expression moves the
//      landmarks least);
//   3. moves K0 along each key shape to the level it rests at in those frames (the median of its
//      coefficients): this corrects what of K0's error the key shapes can express;
//   3b. for step 4, takes out of those frames' coefficients what follows the head's turn (a shape
//      that rises and falls with the turn stands in for an error of K0's depth, which step 4 can
//      then correct);
//   4. moves each landmark of K0 by the robust mean (Huber, in 3D through each frame's pose) of
//      what those frames' fits leave unexplained: the rest of the error.
// The frames' noise averages out instead of being baked in.

#include <string>
#include <vector>

#include "facetrack/core/tracking_csv.hpp"
#include "facetrack/retarget/avatar.hpp"
#include "facetrack/retarget/key_shapes.hpp"
#include "facetrack/retarget/retargeter.hpp"

namespace facetrack {

struct NeutralCalibrationOptions {
  // Rounds of the steps (0: K0 stays the start). Each round takes K0 part of the way to where
  // the steps would leave it unchanged (the frames' fits put part of its error into their pose
  // and coefficients), so the error shrinks round by round: 8 rather than 2 took the synthetic
  // bar cases from 0.0429 / 0.0535 / 0.0521 to 0.0386 / 0.0484 / 0.0441 of MAE (with the
  // retargeter's 8 alternations; docs/results.md, "A cheaper neutral frame search, and calibration rounds").
  int rounds = 8;
  // The least expressive share of the frames that K0 is estimated from (step 2).
  double neutral_share = 0.5;
  // Step 3 (false: only step 4).
  bool rest_levels = true;
  // The quantile of a shape's coefficients over those frames taken as its rest level.
  double rest_quantile = 0.5;
  // Step 3b (false: step 4 takes the coefficients as fitted). On turning photo clips of other
  // people it took r(jawOpen) from 0.885 to 0.930 (docs/results.md, "Other people's faces").
  bool turn_trends = true;
  // The coefficients may go this far below 0 in the calibration's fits (step 1).
  double lower_bound = -1.0;
  // Weight of the previous K0 in each landmark's least-squares update, in frames: 1 makes it
  // count as much as one frame's observation (it settles the depth of frontal views).
  double prior_frames = 1.0;
  // Residual beyond which a frame's landmark counts less (Huber), as a fraction of the
  // inter-ocular distance.
  double robust_threshold = 0.02;
  // At most this many candidates are used, evenly spread over the window (each round retargets
  // every one, so this bounds the calibration's time): 30 s of a 30 fps file give some 180 (at
  // 8 rounds, 180 rather than 90 gain the synthetic bar cases 0.0002-0.0008 of MAE for 0.3 ms a
  // frame of bench_retarget's 900).
  int max_frames = 90;
  // The alternations and joint iterations of each frame's fit in a round (RetargetOptions'
  // alternations and joint_iterations). Each round's fit of a frame starts from its fit in the
  // round before, so a few alternations a round converge over the rounds; the joint step makes
  // the calibration worse (docs/results.md).
  int fit_alternations = 2;
  int fit_joint_iterations = 0;

  void validate() const;  // throws Error
};

struct NeutralCalibration {
  Points3D neutral;         // K0: 68 x 3, the avatar's axes and units
  int candidates = 0;       // frames considered
  std::vector<int> frames;  // frame numbers K0 was estimated from
  double residual = 0.0;    // RMS of what the last round's fits left unexplained, fraction of the inter-ocular distance
  int rounds = 0;           // done
};

// `candidates`: confident, near-frontal tracked frames (their `shape`s are used; thinned to
// options.max_frames); `start`: the first K0 (e.g. choose_neutral_frame's frame lifted to 3D,
// lift_to_3d). `landmark_avatar` is the avatar reduced to its 68 landmark vertices (or the whole
// avatar). Throws Error when there is no candidate.
NeutralCalibration calibrate_neutral(const std::vector<FrameResult>& candidates, const Avatar& landmark_avatar,
                                     const Points3D& start, const RetargetOptions& retarget_options,
                                     const KeyShapeOptions& key_shape_options,
                                     const NeutralCalibrationOptions& options = {});

// One frame's contribution to a calibration: its landmarks, and the pose and coefficients a
// Retargeter found with the key shapes of the current K0.
struct CalibrationFrame {
  int frame = 0;
  Shape2D shape;
  WeakPerspectivePose pose;
  Eigen::VectorXd coefficients;  // one per key shape
};

// Steps 2 to 4 alone, for callers that retargeted the frames themselves (the live calibration
// reuses each frame's own retargeting): the new K0. `keys` are the key shapes the coefficients
// refer to.
NeutralCalibration update_neutral(const std::vector<CalibrationFrame>& frames, const KeyShapes& keys,
                                  const NeutralCalibrationOptions& options = {});

}  // namespace facetrack
