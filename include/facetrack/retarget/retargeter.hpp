#pragma once
// Blendshape coefficients from 2D landmarks (paper section 3, eq. 20-21): per frame, minimise
//
//     E(pose, b) / s^2 + lambda |b|^2 + mu sum_j b_j + nu sum_(i,j antagonists) b_i b_j
//         - w1 ln N(b, b_-1, b_-2)                          over the pose and b in [0, 1]
//
// where E is the weighted weak-perspective reprojection error of K0 + sum_j b_j K_j against the
// 68 tracked landmarks, s^2 the landmark noise variance relative to `reference_noise`, and N the
// animation prior (animation_prior.hpp). Beyond the paper:
// - the ridge (lambda) and the sparsity term (mu: b >= 0, so it is an L1 norm) keep the shapes
//   that 68 landmarks cannot tell apart, or hardly see, at 0 unless the landmarks need them;
// - the antagonist term (nu) keeps opposite shapes (eyeWide and eyeSquint, mouthSmile and
//   mouthFrown, ...) from cancelling each other out at the landmarks;
// - s^2 is measured on the sequence (the residuals of the fits), so that the prior terms weigh
//   as much against the landmarks as the landmarks' own noise warrants: more for a small or
//   noisy face, less for a large, clean one.
// The solve alternates (a) the pose by Levenberg-Marquardt (Ceres) with b fixed and (b) b with the
// pose fixed: a convex quadratic over the box, minimised exactly by an active-set method
// (src/retarget/box_qp.hpp); then it refines both together (Ceres, bounded Levenberg-Marquardt).
// The mixture and the antagonist products are not least-squares terms: each step replaces them by
// a quadratic that touches them at the current b (the mixture's majoriser, animation_prior.hpp;
// the products' tangent plane).
//
// The key shapes and the prior are immutable; the Retargeter holds the per-sequence state (the
// previous coefficient vectors, the pose and the noise estimate). fit_frame() is the stateless form.

#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "facetrack/core/geometry.hpp"
#include "facetrack/core/geometry3d.hpp"
#include "facetrack/retarget/animation_prior.hpp"
#include "facetrack/retarget/key_shapes.hpp"
#include "facetrack/retarget/landmark_weights.hpp"

namespace facetrack {

struct RetargetOptions {
  // w1 of eq. 21 (0: no prior). Like the other prior terms it is relative to the landmark
  // noise, so it means the same at any face size.
  double prior_weight = 0.1;
  // lambda: the ridge on the coefficients.
  double coefficient_weight = 3.0;
  // mu: the sparsity (L1) weight.
  double sparsity_weight = 5.0;
  // nu: the weight of the products of antagonistic shapes, and the pairs: each a pair of name
  // prefixes (every shape starting with the first against every one starting with the second
  // on the same side: "Left" with "Left", "Right" with "Right", and unsided names with all).
  double antagonist_weight = 5.0;
  std::vector<std::pair<std::string, std::string>> antagonists = {
      {"eyeWide", "eyeSquint"},     {"eyeWide", "eyeBlink"},         {"mouthSmile", "mouthFrown"},
      {"browDown", "browOuterUp"},  {"browDown", "browInnerUp"},     {"jawLeft", "jawRight"},
      {"mouthLeft", "mouthRight"},  {"mouthPucker", "mouthStretch"}, {"mouthPucker", "mouthSmile"},
      {"mouthFunnel", "mouthSmile"}};
  // The residuals E is measured in are pixels of a face whose 3D inter-ocular distance (K0's
  // points 36-45) projects to this many pixels, so the weights mean the same at any resolution.
  double reference_inter_ocular = 100.0;
  // The landmark noise (standard deviation per coordinate, in those reference pixels) at which
  // the weights above apply as they are. With adapt_to_noise, the Retargeter measures the noise
  // of its sequence (a running estimate that starts here, as if measured over 5 frames) and
  // scales every prior term by (measured / reference_noise)^2; the stateless fit_frame() uses
  // `noise` as given.
  double reference_noise = 0.7;
  bool adapt_to_noise = true;
  // Time constant of the running noise estimate, frames.
  double noise_time_constant = 30.0;
  // Weights of the squared residuals in E by region, the nose and the eyes 1: about the inverse
  // of the tracker's error variance in each region against the eyes' (dev split, inter-ocular
  // NME: eyes 2.43%, nose 2.49, lips 3.02, brows 4.20, jaw 5.87; (2.43 / 4.20)^2 = 0.33), so
  // that the solve trusts each point as far as the tracker places it. The jaw points slide
  // along the silhouette as well (the key shapes' are fixed vertices). With these instead of the
  // jaw alone at 0.25, the demo video and its harder versions lost about half their asymmetric
  // brow activity and a fifth of the rare shapes' (docs/results.md, "Landmark weights from the
  // tracker's error").
  RegionWeights weights{0.17, 0.33, 0.65};
  // Alternations of the pose and coefficient steps per frame (fewer when the coefficients stop
  // moving), and the pose step's iteration limit (the coefficient step is exact). Each
  // alternation renews the prior terms' quadratic forms at the current b, so more of them bring
  // the solve nearer the minimum of the whole objective: 8 (with no joint iteration) instead of
  // 3 (with 1) took the synthetic benchmark's bar cases from 0.0429 / 0.0535 / 0.0521 to
  // 0.0389 / 0.0518 / 0.0492 with the calibration as it was, in 1.2 ms a frame
  // (docs/results.md, "More alternations" and "A cheaper neutral frame search, and calibration rounds").
  // (A frame without a previous pose gets at least 3 alternations and 4 joint iterations.)
  int alternations = 8;
  int pose_iterations = 10;
  // Then Levenberg-Marquardt over pose and b together for at most this many iterations:
  // alternation alone converges slowly where pose and expression trade off (pitch against
  // jawOpen), above all on a frame without a previous pose, which gets 4 x this, at least 4.
  // With enough alternations the joint step adds nothing but time on the synthetic benchmark
  // (8 alternations with 1: 0.0389 / 0.0521 / 0.0502, 0.25 ms more a frame). 0: the paper's
  // alternation alone on frames with a previous pose.
  int joint_iterations = 0;
  // The coefficients' lower bound: 0 for animation. The neutral calibration lets them go below
  // 0, so that a frame more neutral than the current K0 says by how much.
  double coefficient_lower_bound = 0.0;
  // Blendshapes left out of the solve and written as 0: those whose name starts with one of
  // these. Eye gaze moves only eyelid skin, which 68 landmarks barely see; mouthClose with
  // jawOpen can explain a chin that moved under lips that did not (docs/retargeting.md). An
  // animation prior must leave out the same shapes.
  std::vector<std::string> excluded_prefixes = {"eyeLook", "mouthClose"};

  void validate() const;  // throws Error
};

struct RetargetResult {
  bool success = false;
  std::string message;           // Ceres' termination report of the last step, or why it failed
  Eigen::VectorXd coefficients;  // one per key shape, in the key shapes' order; excluded: 0
  WeakPerspectivePose pose;      // of K0 + sum b_j K_j
  double rms_error = 0.0;        // weighted RMS reprojection error, pixels
  double noise = 0.0;            // the landmark noise the solve assumed, reference pixels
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

  // One frame of a sequence: uses the stored history, pose and noise estimate, then updates
  // them. Throws Error for a shape that is not 68 finite points.
  RetargetResult fit(const Shape2D& landmarks);
  // A frame the tracker lost: the next fit() starts without history (the noise estimate stays).
  void reset();
  // New key shapes for the same sequence (a refined neutral face): the state is kept. The
  // names must be the same. Throws Error otherwise.
  void set_key_shapes(KeyShapes keys);
  // The running estimate of the landmark noise, reference pixels.
  double noise() const { return noise_; }

  // The stateless form: `previous` holds the most recent solved-coefficient vectors first
  // (solved() order; at most the prior's history is used), `initial` the pose to start from (or
  // nullptr for a closed-form start), `noise` the landmark noise in reference pixels (<= 0:
  // reference_noise).
  RetargetResult fit_frame(const Shape2D& landmarks, const std::vector<Eigen::VectorXd>& previous,
                           const WeakPerspectivePose* initial, double noise = 0.0) const;

  // The coefficients of the solved shapes (solved() order) of a full result vector, and back.
  Eigen::VectorXd solved_coefficients(const Eigen::VectorXd& all) const;
  Eigen::VectorXd all_coefficients(const Eigen::VectorXd& solved) const;

  // Pairs of antagonistic solved shapes (indices in solved() order), from the options' prefixes.
  const std::vector<std::pair<int, int>>& antagonist_pairs() const { return antagonist_pairs_; }

 private:
  void prepare_basis();
  void update_noise(const RetargetResult& result);

  KeyShapes keys_;
  RetargetOptions options_;
  AnimationPrior prior_;
  std::vector<int> solved_;
  std::vector<std::pair<int, int>> antagonist_pairs_;
  Eigen::MatrixXd basis_;  // 3 * points x solved: the solved K_j flattened
  Eigen::VectorXd weights_;
  double key_iod_ = 1.0;
  // Per-sequence state.
  std::vector<Eigen::VectorXd> history_;
  bool has_pose_ = false;
  WeakPerspectivePose last_pose_;
  double noise_ = 0.0;  // 0: none measured yet
  int noise_frames_ = 0;
};

}  // namespace facetrack
