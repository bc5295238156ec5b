#pragma once
// Synthetic tracked sequences with known truth, for measuring retargeting the way users meet it:
// a face of some identity making known expressions under known head motion, seen by a tracker
// whose landmarks are noisy and carry a constant per-person bias. bench_retarget sweeps these
// (docs/retargeting.md), and the tests use small ones.
//
// Frame t: the user's 3D landmarks N_u + sum_j b_j(t) D_j (N_u the user's neutral, D_j the
// expression displacements), projected by a weak-perspective pose p(t) (image =
// scale * (R F x)_xy + T, weak_perspective.hpp), plus the per-person offset o (one 2D vector per
// landmark, fixed for the sequence, in pixels) and white noise n(t):
//
//     s(t) = p(t)(N_u + sum_j b_j(t) D_j) + o + n(t).

#include <Eigen/Core>
#include <string>
#include <vector>

#include "facetrack/core/geometry3d.hpp"
#include "facetrack/core/tracking_csv.hpp"
#include "facetrack/retarget/animation_prior_training.hpp"
#include "facetrack/retarget/avatar.hpp"
#include "facetrack/retarget/key_shapes.hpp"
#include "facetrack/retarget/landmark_model_3d.hpp"

namespace facetrack {

// Whose face it is.
enum class SyntheticIdentity {
  Avatar,  // the avatar's own landmark neutral and blendshapes
  Random,  // the 3D landmark model's mean plus unit-variance random identity coefficients
};

struct SyntheticSequenceOptions {
  int frames = 900;
  double fps = 30.0;
  // Distance between the outer eye corners (points 36 and 45) of the frontal neutral face, pixels.
  double inter_ocular = 70.0;
  int image_width = 640;
  int image_height = 480;
  // Smooth random head rotation (sums of slow sinusoids) peaking at these angles, degrees.
  double max_yaw_degrees = 30.0;
  double max_pitch_degrees = 30.0;
  double max_roll_degrees = 10.0;
  // Gaussian noise per landmark coordinate and frame, pixels.
  double noise = 0.5;
  // Standard deviation of the per-person offset, per landmark coordinate, pixels.
  double person_offset = 0.0;
  SyntheticIdentity identity = SyntheticIdentity::Avatar;
  // How the avatar's expressions reach another identity's face (the truth's D_j).
  ExpressionTransfer transfer = ExpressionTransfer::Displacement;
  // The expressions: synthesize_animation's generator (its seed is ignored: `seed` drives all).
  SyntheticAnimationOptions animation;
  // Blendshapes held at 0 in the truth: those whose name starts with one of these (the shapes
  // a retargeter leaves out of its solve, RetargetOptions::excluded_prefixes).
  std::vector<std::string> still_prefixes = {"eyeLook", "mouthClose"};
  unsigned seed = 1;

  void validate() const;  // throws Error
};

struct SyntheticSequence {
  std::vector<FrameResult> frames;  // success, confidence, shape, timestamp; pose as the truth's
  Eigen::MatrixXd coefficients;     // frames x blendshapes, in the avatar's order
  std::vector<WeakPerspectivePose> poses;
  Points3D user_neutral;  // N_u (68 x 3, the avatar's units)
};

// `landmark_model` supplies the random identities (unused for SyntheticIdentity::Avatar).
// Throws Error for invalid options or an avatar / model without 68 landmarks.
SyntheticSequence make_synthetic_sequence(const Avatar& avatar, const LandmarkModel3D& landmark_model,
                                          const SyntheticSequenceOptions& options);

}  // namespace facetrack
