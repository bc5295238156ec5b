#pragma once
// The user's 3D base shape K0 (paper section 3): a 3D point distribution model of the 68
// landmarks (mean + identity basis, e.g. ../shared/avatars/ict-face/ibug68_*.txt) fitted under
// weak perspective to the 2D landmarks of a neutral frontal frame, which gives the landmarks a
// depth; and the automatic choice of that frame from the first seconds of a video.

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "facetrack/core/geometry.hpp"
#include "facetrack/core/tracking_csv.hpp"
#include "facetrack/retarget/avatar.hpp"
#include "facetrack/retarget/landmark_weights.hpp"
#include "facetrack/retarget/pose_fit.hpp"

namespace facetrack {

struct LandmarkFitOptions {
  // Alternations of pose (Levenberg-Marquardt) and identity (a linear ridge solve).
  int iterations = 8;
  // Identity modes used (the first ones; 0: all).
  int max_modes = 0;
  // The expected landmark error, as a fraction of the inter-ocular distance of the image: the
  // identity coefficients are unit-variance, so the ridge weight is (noise in pixels)^2.
  // Larger values keep the shape nearer the mean.
  double landmark_noise = 0.03;
  // The regions' weights: the retargeter's (RetargetOptions), but for a heavier jaw.
  RegionWeights weights{0.25, 0.33, 0.65};

  void validate() const;  // throws Error
};

struct LandmarkFit {
  Points3D shape;            // 68 x 3, model units and axes (the user's K0)
  Eigen::VectorXd identity;  // the identity coefficients
  WeakPerspectivePose pose;  // image = pose.project(shape)
  double residual = 0.0;     // weighted RMS reprojection error / inter-ocular distance
};

class LandmarkModel3D {
 public:
  LandmarkModel3D() = default;
  // mean: 68 x 3; basis: 204 x K, column k is mode k flattened (x0 y0 z0 x1 ...).
  LandmarkModel3D(Points3D mean, Eigen::MatrixXd basis);
  // The ICT text files: "vertex_id x y z" lines, and one mode a line (204 values); '#' comments.
  // Throws Error naming file:line.
  static LandmarkModel3D load(const std::filesystem::path& mean_file, const std::filesystem::path& basis_file);

  int num_modes() const { return static_cast<int>(basis_.cols()); }
  const Points3D& mean() const { return mean_; }
  const Eigen::MatrixXd& basis() const { return basis_; }
  Points3D instance(const Eigen::VectorXd& identity) const;

  // The MAP identity and pose for a 68-point image shape (0-based pixels).
  LandmarkFit fit(const Shape2D& shape, const LandmarkFitOptions& options = {}) const;

 private:
  Points3D mean_;
  Eigen::MatrixXd basis_;
};

// The 3D points that project exactly onto `image` under `pose`, each at the camera depth of the
// corresponding point of `model_points`: the observed shape lifted to 3D by the model's depth.
// Used for the user's K0, so that the neutral frame itself is reproduced with all coefficients
// 0 (what the identity model cannot explain would otherwise be taken up by the blendshapes in
// every frame). Throws Error for mismatched sizes.
Points3D lift_to_3d(const Shape2D& image, const Points3D& model_points, const WeakPerspectivePose& pose);

// How far a 3D landmark shape (68 x 3, e.g. an avatar's landmark neutral) is from the faces the
// model describes.
struct ModelDistance {
  // The RMS distance, as a fraction of the inter-ocular distance, between the shape (aligned to
  // the model's mean by a similarity, Umeyama) and its MAP identity fit (the ridge as
  // LandmarkFitOptions::landmark_noise). 0 for the mean; up to about 0.02 for the model's own
  // random faces (unit-variance identity coefficients, which the ridge shrinks); a stylised face
  // (large eyes, a small mouth) is farther.
  double residual = 0.0;
  // The similarity's scale from the shape to the model: 1 when both are in the same units.
  double scale = 1.0;
};
// Throws Error for a shape without 68 points.
ModelDistance distance_from_model(const LandmarkModel3D& model, const Points3D& shape, double landmark_noise = 0.03);

struct NeutralFrameOptions {
  // Look for the neutral frame among the frames with timestamp < first timestamp + this: the
  // calibration window of files (SequenceRetargeter's offline mode, which holds it back). 30 s
  // rather than the first few: K0 is then estimated from more expressions and head turns, which
  // is what a face that never rests for long needs (docs/results.md, "Animation on unseen faces").
  double search_seconds = 30.0;
  // Frames more rotated than this (yaw or pitch of the fitted pose) are not candidates.
  double max_rotation_degrees = 25.0;
  // Score = fit residual (an expression the identity model cannot explain) + mouth opening
  // (inner lips, / inter-ocular) + rotation_penalty * rotation in degrees.
  double rotation_penalty = 0.002;
  // The identity fit that the score's residual and rotation need costs more than ten pose fits
  // of the mean face. So every confident frame is scored first with the mean face's pose and
  // residual (which also decides whether it is near-frontal), and only this many of the best
  // scored so are fitted and scored exactly. Fitting every candidate took half of the
  // retargeting's time, for the same choice (docs/results.md, "A cheaper neutral frame search,
  // and calibration rounds").
  int fitted_candidates = 12;

  void validate() const;  // throws Error
};

struct NeutralFrameChoice {
  std::size_t index = 0;  // into the frames given
  int frame = 0;          // its frame number
  double score = 0.0;
  LandmarkFit fit;
  int candidates = 0;                          // frames considered
  std::vector<std::size_t> candidate_indices;  // those frames (into the frames given)
  std::string reason;                          // how it was chosen, for the log
};

// Picks a confident (confidence at least the median of the window's successful frames),
// near-frontal, low-expression successful frame from the start of the sequence; widens the
// search to the whole sequence when the window has no candidate. Throws Error when no frame
// succeeded at all.
NeutralFrameChoice choose_neutral_frame(const std::vector<FrameResult>& frames, const LandmarkModel3D& model,
                                        const NeutralFrameOptions& options = {},
                                        const LandmarkFitOptions& fit_options = {});

}  // namespace facetrack
