#pragma once
// Blendshape coefficients from 2D landmarks (paper section 3, eq. 20-21): per frame, minimise
//
//     E(pose, b) - w1 ln N(b, b_-1, b_-2)
//
// where E is the weighted weak-perspective reprojection error of K0 + sum_j b_j K_j against the
// 68 tracked landmarks and N the animation prior. Alternates (a) the pose by Levenberg-Marquardt
// with b fixed and (b) b in [0, 1] with the pose fixed (Ceres, bounded trust region; the prior
// enters through its quadratic majoriser, animation_prior.hpp, renewed at every alternation).
//
// The key shapes and the prior are immutable; the Retargeter holds the per-sequence state (the
// previous coefficient vectors and pose). fit_frame() is the stateless form.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "facetrack/core/geometry.hpp"
#include "facetrack/retarget/animation_prior.hpp"
#include "facetrack/retarget/key_shapes.hpp"
#include "facetrack/core/geometry3d.hpp"

namespace facetrack {

struct RetargetOptions {
  // w1 of eq. 21; 0 disables the prior. The paper's 0.5 belongs to its own (unstated) pixel
  // units; with E normalised as below, 0.1 is the best of 0.1, 0.5 and 2 on the synthetic
  // benchmark (docs/retargeting.md), so that is the default.
  double prior_weight = 0.1;
  // Weight lambda of a ridge term lambda |b|^2 (same units as E). 68 landmarks do not tell apart
  // every one of 51 shapes: some pairs nearly cancel (eyeWide against eyeSquint), and without
  // the ridge the solve uses both at once. docs/retargeting.md has the measurements behind the
  // default.
  double coefficient_weight = 3.0;
  // E is measured in pixels of a face whose 3D inter-ocular distance (K0's points 36-45) would
  // project to this many pixels, so that prior_weight means the same at any image resolution.
  double reference_inter_ocular = 100.0;
  // Weight of the jaw points 0-16 in E (squared residuals): a tracker's jaw points slide along
  // the silhouette as the head turns, the key shapes' are fixed vertices.
  double jaw_weight = 0.25;
  // Alternations of the pose and coefficient steps per frame, and each step's iteration limit.
  // (A frame without a previous pose gets at least 3 alternations and 4 x joint_iterations.)
  int alternations = 1;
  int pose_iterations = 10;
  int coefficient_iterations = 10;
  // Then Levenberg-Marquardt over pose and b together (b still in [0, 1]) for at most this many
  // iterations: alternation alone converges slowly where pose and expression trade off. 0: the
  // paper's alternation only.
  int joint_iterations = 5;
  // Blendshapes left out of the solve and written as 0: those whose name starts with one of
  // these. Eye gaze moves only eyelid skin, which 68 landmarks barely see. mouthClose closes the
  // lips of an open jaw, so with jawOpen it can explain a chin that moved under lips that did
  // not: the jaw's landmarks are the tracker's least accurate, and on the demo video the pair
  // took up their noise (r(jawOpen, lip opening) 0.80 with it, 0.87 without; the synthetic
  // benchmark's MAE is the same either way; docs/results.md). An animation prior must leave
  // out the same shapes.
  std::vector<std::string> excluded_prefixes = {"eyeLook", "mouthClose"};

  void validate() const;  // throws Error
};

struct RetargetResult {
  bool success = false;
  std::string message;           // Ceres' termination report of the last step, or why it failed
  Eigen::VectorXd coefficients;  // one per key shape, in the key shapes' order; excluded: 0
  WeakPerspectivePose pose;      // of K0 + sum b_j K_j
  double rms_error = 0.0;        // weighted RMS reprojection error, pixels
  double prior_energy = 0.0;     // -ln N at the solution (0 without a prior)
  int alternations = 0;          // done
};

class Retargeter {
 public:
  // Throws Error when the prior's blendshapes are not exactly the solved ones (the key shapes'
  // names without the excluded).
  Retargeter(KeyShapes keys, RetargetOptions options = {}, AnimationPrior prior = {});

  const KeyShapes& key_shapes() const { return keys_; }
  const RetargetOptions& options() const { return options_; }
  const AnimationPrior& prior() const { return prior_; }
  // Indices (into the key shapes) of the solved blendshapes, in the prior's order.
  const std::vector<int>& solved() const { return solved_; }

  // One frame of a sequence: uses the stored history and pose, then appends this frame's.
  // Throws Error for a shape that is not 68 finite points.
  RetargetResult fit(const Shape2D& landmarks);
  // A frame the tracker lost: the next fit() starts without history.
  void reset();

  // The stateless form: `previous` holds the most recent solved-coefficient vectors first
  // (solved() order; at most the prior's history is used), `initial` the pose to start from (or
  // nullptr for a closed-form start).
  RetargetResult fit_frame(const Shape2D& landmarks, const std::vector<Eigen::VectorXd>& previous,
                           const WeakPerspectivePose* initial) const;

  // The coefficients of the solved shapes (solved() order) of a full result vector, and back.
  Eigen::VectorXd solved_coefficients(const Eigen::VectorXd& all) const;
  Eigen::VectorXd all_coefficients(const Eigen::VectorXd& solved) const;

 private:
  KeyShapes keys_;
  RetargetOptions options_;
  AnimationPrior prior_;
  std::vector<int> solved_;
  Eigen::MatrixXd basis_;  // 204 x solved: the solved K_j flattened
  Eigen::VectorXd weights_;
  double key_iod_ = 1.0;
  // Per-sequence state.
  std::vector<Eigen::VectorXd> history_;
  bool has_pose_ = false;
  WeakPerspectivePose last_pose_;
};

}  // namespace facetrack
