#include "facetrack/retarget/synthetic_sequence.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include "facetrack/core/error.hpp"
#include "facetrack/retarget/key_shapes.hpp"

namespace facetrack {

void SyntheticSequenceOptions::validate() const {
  if (frames < 1) throw Error("synthetic sequence: frames must be at least 1");
  if (!(fps > 0)) throw Error("synthetic sequence: fps must be positive");
  if (!(inter_ocular > 0)) throw Error("synthetic sequence: inter_ocular must be positive");
  if (image_width < 1 || image_height < 1) throw Error("synthetic sequence: the image size must be positive");
  for (double a : {max_yaw_degrees, max_pitch_degrees, max_roll_degrees})
    if (!(a >= 0 && a < 90)) throw Error("synthetic sequence: rotation limits must be in [0, 90) degrees");
  if (!(noise >= 0) || !(person_offset >= 0)) throw Error("synthetic sequence: noise and offset must be >= 0");
  animation.validate();
}

namespace {

constexpr double kRadiansPerDegree = 3.14159265358979323846 / 180.0;

// A smooth random angle: three sinusoids of 0.03-0.25 Hz, scaled to peak at `limit` radians.
std::vector<double> smooth_angles(int frames, double fps, double limit, std::mt19937& rng) {
  std::uniform_real_distribution<double> frequency(0.03, 0.25), phase(0, 2 * 3.14159265358979323846);
  double f[3], p[3];
  for (int k = 0; k < 3; ++k) {
    f[k] = frequency(rng);
    p[k] = phase(rng);
  }
  std::vector<double> out(static_cast<std::size_t>(frames));
  double peak = 1e-12;
  for (int t = 0; t < frames; ++t) {
    double v = 0;
    for (int k = 0; k < 3; ++k) v += std::sin(2 * 3.14159265358979323846 * f[k] * t / fps + p[k]);
    out[static_cast<std::size_t>(t)] = v;
    peak = std::max(peak, std::abs(v));
  }
  for (double& v : out) v *= limit / peak;
  return out;
}

Points3D user_neutral_of(const Avatar& avatar, const LandmarkModel3D& model, const SyntheticSequenceOptions& options,
                         std::mt19937& rng) {
  if (options.identity == SyntheticIdentity::Avatar) return avatar.landmark_neutral();
  if (model.num_modes() == 0) throw Error("synthetic sequence: a random identity needs a 3D landmark model");
  std::normal_distribution<double> unit(0.0, 1.0);
  Eigen::VectorXd identity(model.num_modes());
  for (Eigen::Index k = 0; k < identity.size(); ++k) identity(k) = unit(rng);
  return model.instance(identity);
}

std::vector<Points3D> expression_displacements(const Avatar& avatar, const Points3D& user_neutral,
                                               const SyntheticSequenceOptions& options) {
  if (options.transfer == ExpressionTransfer::Deformation)
    return make_key_shapes(avatar, user_neutral, {ExpressionTransfer::Deformation, {}}).deltas;
  std::vector<Points3D> deltas;
  for (int j = 0; j < avatar.num_blendshapes(); ++j) deltas.push_back(avatar.landmark_delta(j));
  return deltas;
}

Eigen::MatrixXd truth_coefficients(const Avatar& avatar, const SyntheticSequenceOptions& options) {
  SyntheticAnimationOptions animation = options.animation;
  animation.fps = options.fps;
  animation.seed = options.seed;
  Eigen::MatrixXd truth = synthesize_animation(avatar.names(), options.frames, animation);
  for (int j = 0; j < avatar.num_blendshapes(); ++j)
    for (const auto& prefix : options.still_prefixes)
      if (!prefix.empty() && avatar.names()[static_cast<std::size_t>(j)].rfind(prefix, 0) == 0) truth.col(j).setZero();
  return truth;
}

// Smooth head motion: rotation within the limits, the face's size breathing by +-10% and its
// centre wandering over the middle of the image.
std::vector<WeakPerspectivePose> head_motion(const Points3D& user_neutral, const SyntheticSequenceOptions& options,
                                             std::mt19937& rng) {
  const auto yaw = smooth_angles(options.frames, options.fps, options.max_yaw_degrees * kRadiansPerDegree, rng);
  const auto pitch = smooth_angles(options.frames, options.fps, options.max_pitch_degrees * kRadiansPerDegree, rng);
  const auto roll = smooth_angles(options.frames, options.fps, options.max_roll_degrees * kRadiansPerDegree, rng);
  const double model_iod = (user_neutral.row(36) - user_neutral.row(45)).norm();
  if (!(model_iod > 0)) throw Error("synthetic sequence: the neutral face's outer eye corners coincide");
  const Eigen::Vector2d centre(0.5 * options.image_width, 0.5 * options.image_height);
  const Eigen::Vector2d wander(0.06 * options.image_width, 0.06 * options.image_height);
  std::vector<WeakPerspectivePose> poses;
  for (int t = 0; t < options.frames; ++t) {
    const auto k = static_cast<std::size_t>(t);
    WeakPerspectivePose pose;
    pose.rotation = Eigen::Vector3d(pitch[k], yaw[k], roll[k]);
    pose.scale = options.inter_ocular / model_iod * (1.0 + 0.1 * std::sin(t * 0.01));
    pose.translation = centre + Eigen::Vector2d(wander.x() * std::sin(t * 0.013), wander.y() * std::cos(t * 0.017));
    poses.push_back(pose);
  }
  return poses;
}

}  // namespace

SyntheticSequence make_synthetic_sequence(const Avatar& avatar, const LandmarkModel3D& landmark_model,
                                          const SyntheticSequenceOptions& options) {
  options.validate();
  if (avatar.landmark_indices().size() != 68) throw Error("synthetic sequence: the avatar needs 68 landmarks");
  std::mt19937 rng(options.seed);
  SyntheticSequence sequence;
  sequence.user_neutral = user_neutral_of(avatar, landmark_model, options, rng);
  const std::vector<Points3D> deltas = expression_displacements(avatar, sequence.user_neutral, options);
  sequence.coefficients = truth_coefficients(avatar, options);
  sequence.poses = head_motion(sequence.user_neutral, options, rng);

  std::normal_distribution<double> offset(0.0, options.person_offset > 0 ? options.person_offset : 1.0);
  Shape2D person_offset = Shape2D::Zero(68, 2);
  if (options.person_offset > 0)
    for (Eigen::Index i = 0; i < person_offset.size(); ++i) person_offset.data()[i] = offset(rng);
  std::normal_distribution<double> noise(0.0, options.noise > 0 ? options.noise : 1.0);
  std::uniform_real_distribution<double> confidence(0.7, 0.95);
  for (int t = 0; t < options.frames; ++t) {
    Points3D face = sequence.user_neutral;
    for (std::size_t j = 0; j < deltas.size(); ++j)
      face += sequence.coefficients(t, static_cast<Eigen::Index>(j)) * deltas[j];
    const WeakPerspectivePose& pose = sequence.poses[static_cast<std::size_t>(t)];
    FrameResult frame;
    frame.frame = t;
    frame.timestamp = t / options.fps;
    frame.success = true;
    frame.confidence = confidence(rng);
    frame.shape = pose.project(face) + person_offset;
    if (options.noise > 0)
      for (Eigen::Index i = 0; i < frame.shape.size(); ++i) frame.shape.data()[i] += noise(rng);
    frame.rotation = pose.rotation;
    frame.scale = pose.scale;
    frame.translation = pose.translation;
    sequence.frames.push_back(std::move(frame));
  }
  return sequence;
}

}  // namespace facetrack
