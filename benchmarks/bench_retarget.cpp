// Retargeting benchmark on synthetic truth (docs/retargeting.md quotes its figures).
//
// The avatar's own 68 landmarks, animated by known smooth coefficient sequences (the synthetic
// generator with seeds the shipped prior was not trained on; eye gaze at 0) and projected under
// known smooth random poses (yaw and pitch up to 30 degrees, roll up to 10, an inter-ocular
// distance of about 100 px), plus Gaussian noise of 0.5 px per coordinate. The user's face is
// the avatar's neutral, so the true key shapes are the avatar's blendshapes. Prints the
// coefficient mean absolute error over the solved shapes, the pose error and the time per
// frame on one thread, without and with the animation prior.
//
//   build/bin/bench_retarget [--data DIR] [--prior FILE] [--frames N] [--seed S] [--noise PX]
//                            [--alternations N] [--joint N] [--prior-weight W]
//                            [--coefficient-weight W] [--exclude PREFIX,PREFIX,...]
//   (`--help` gives the defaults: RetargetOptions' own, including the excluded shapes)
//
// Shapes left out of the solve are 0 in the truth: the benchmark measures how well the solved
// shapes are recovered, not what leaving a shape out costs (that is a modelling choice, made
// on real video: docs/results.md).

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "cli_options.hpp"
#include "facetrack/core/error.hpp"
#include "facetrack/core/model_file.hpp"
#include "facetrack/retarget/animation_prior_training.hpp"
#include "facetrack/retarget/avatar.hpp"
#include "facetrack/retarget/key_shapes.hpp"
#include "facetrack/retarget/retargeter.hpp"

using namespace facetrack;

namespace {

constexpr double kDegrees = 57.29577951308232;

// A smooth random angle: three sinusoids of 0.03-0.25 Hz, scaled to peak at `limit` radians.
std::vector<double> smooth_angles(int frames, double fps, double limit, std::mt19937& rng) {
  std::uniform_real_distribution<double> frequency(0.03, 0.25), phase(0, 6.283185307179586);
  double f[3], p[3];
  for (int k = 0; k < 3; ++k) {
    f[k] = frequency(rng);
    p[k] = phase(rng);
  }
  std::vector<double> out(static_cast<std::size_t>(frames));
  double peak = 1e-12;
  for (int t = 0; t < frames; ++t) {
    double v = 0;
    for (int k = 0; k < 3; ++k) v += std::sin(6.283185307179586 * f[k] * t / fps + p[k]);
    out[static_cast<std::size_t>(t)] = v;
    peak = std::max(peak, std::abs(v));
  }
  for (double& v : out) v *= limit / peak;
  return out;
}

struct Figures {
  double mae = 0, worst_shape_mae = 0, pose_mean = 0, pose_max = 0, pose_p99 = 0, ms_per_frame = 0;
  int pose_over_2_degrees = 0;
  std::string worst_shape;
  int failures = 0;
};

Figures run(const Retargeter& prototype, const std::vector<Shape2D>& observed, const Eigen::MatrixXd& truth,
            const std::vector<WeakPerspectivePose>& poses) {
  Retargeter retargeter = prototype;
  const auto& solved = retargeter.solved();
  Eigen::VectorXd shape_error = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(solved.size()));
  Figures figures;
  double total_ms = 0;
  std::vector<double> angles;
  for (std::size_t t = 0; t < observed.size(); ++t) {
    const auto start = std::chrono::steady_clock::now();
    const RetargetResult r = retargeter.fit(observed[t]);
    total_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    if (!r.success) {
      ++figures.failures;
      continue;
    }
    for (std::size_t s = 0; s < solved.size(); ++s)
      shape_error(static_cast<Eigen::Index>(s)) +=
          std::abs(r.coefficients(solved[s]) - truth(static_cast<Eigen::Index>(t), solved[s]));
    const double angle = rotation_distance(r.pose.rotation, poses[t].rotation) * kDegrees;
    figures.pose_mean += angle;
    figures.pose_max = std::max(figures.pose_max, angle);
    figures.pose_over_2_degrees += angle > 2.0 ? 1 : 0;
    angles.push_back(angle);
  }
  const double n = static_cast<double>(observed.size() - static_cast<std::size_t>(figures.failures));
  shape_error /= n;
  Eigen::Index worst = 0;
  figures.worst_shape_mae = shape_error.maxCoeff(&worst);
  figures.worst_shape =
      retargeter.key_shapes().names[static_cast<std::size_t>(solved[static_cast<std::size_t>(worst)])];
  figures.mae = shape_error.mean();
  figures.pose_mean /= n;
  if (!angles.empty()) {
    const std::size_t k =
        std::min(angles.size() - 1, static_cast<std::size_t>(0.99 * static_cast<double>(angles.size())));
    std::nth_element(angles.begin(), angles.begin() + static_cast<long>(k), angles.end());
    figures.pose_p99 = angles[k];
  }
  figures.ms_per_frame = total_ms / static_cast<double>(observed.size());
  return figures;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench_retarget: retargeting accuracy and speed on synthetic truth (docs/retargeting.md)"};
  std::filesystem::path root = apps::shared_data_root();
  std::filesystem::path prior_path = "models/animation-prior.ftm";
  int frames = 1800;
  unsigned seed = 1001;
  double noise_px = 0.5;
  RetargetOptions options;  // the options below bind straight to its fields
  app.add_option("--data", root, "The shared data root ($FACETRACK_DATA, else ../shared)")->capture_default_str();
  app.add_option("--prior", prior_path, "Animation prior for the second run")->capture_default_str();
  app.add_option("--frames", frames, "Frames of the synthetic sequence")
      ->check(CLI::Range(10, 1000000))
      ->capture_default_str();
  app.add_option("--seed", seed, "Seed of the sequence, the poses and the noise")->capture_default_str();
  app.add_option("--noise", noise_px, "Gaussian noise per landmark coordinate, pixels")
      ->check(CLI::Range(0.0, 100.0))
      ->capture_default_str();
  app.add_option("--alternations", options.alternations, "Pose/coefficient alternations per frame")
      ->capture_default_str();
  app.add_option("--joint", options.joint_iterations, "Joint Levenberg-Marquardt iterations per frame")
      ->capture_default_str();
  app.add_option("--coefficient-weight", options.coefficient_weight, "Ridge weight on the coefficients")
      ->capture_default_str();
  app.add_option("--prior-weight", options.prior_weight, "w1 of eq. 21 in the run with the prior")
      ->capture_default_str();
  app.add_option("--exclude", options.excluded_prefixes,
                 "Blendshape name prefixes left out of the solve (and 0 in the truth), comma-separated")
      ->delimiter(',')
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    const Avatar avatar = load_avatar(root / "avatars" / "ict-face" / "ict-face.glb");
    const KeyShapes keys = make_key_shapes(avatar, avatar.landmark_neutral());
    double transfer_error = 0;
    for (int j = 0; j < avatar.num_blendshapes(); ++j)
      transfer_error =
          std::max(transfer_error,
                   (keys.deltas[static_cast<std::size_t>(j)] - avatar.landmark_delta(j)).rowwise().norm().maxCoeff());

    // Truth: coefficients (the shapes left out of the solve, eye gaze by default, at 0) and poses.
    SyntheticAnimationOptions animation;
    animation.seed = seed;
    Eigen::MatrixXd truth = synthesize_animation(avatar.names(), frames, animation);
    for (int j = 0; j < avatar.num_blendshapes(); ++j)
      for (const auto& prefix : options.excluded_prefixes)
        if (!prefix.empty() && avatar.names()[static_cast<std::size_t>(j)].rfind(prefix, 0) == 0)
          truth.col(j).setZero();
    std::mt19937 rng(seed);
    const auto yaw = smooth_angles(frames, animation.fps, 30 / kDegrees, rng);
    const auto pitch = smooth_angles(frames, animation.fps, 30 / kDegrees, rng);
    const auto roll = smooth_angles(frames, animation.fps, 10 / kDegrees, rng);
    const double iod = (avatar.landmark_neutral().row(36) - avatar.landmark_neutral().row(45)).norm();
    std::normal_distribution<double> noise(0.0, noise_px);
    std::vector<Shape2D> observed;
    std::vector<WeakPerspectivePose> poses;
    for (int t = 0; t < frames; ++t) {
      WeakPerspectivePose pose;
      pose.rotation = Eigen::Vector3d(pitch[static_cast<std::size_t>(t)], yaw[static_cast<std::size_t>(t)],
                                      roll[static_cast<std::size_t>(t)]);
      pose.scale = 100.0 / iod * (1.0 + 0.1 * std::sin(t * 0.01));
      pose.translation = Eigen::Vector2d(320 + 40 * std::sin(t * 0.013), 240 + 30 * std::cos(t * 0.017));
      Shape2D shape = pose.project(avatar.landmarks(truth.row(t).transpose()));
      for (Eigen::Index i = 0; i < shape.size(); ++i) shape.data()[i] += noise(rng);
      observed.push_back(std::move(shape));
      poses.push_back(pose);
    }

    std::printf("bench_retarget: %d frames at %.0f fps, noise %.2f px, inter-ocular ~100 px, seed %u\n", frames,
                animation.fps, noise_px, seed);
    std::printf("deformation transfer of the avatar onto itself: max landmark error %.2e cm\n", transfer_error);
    auto report = [&](const char* label, const Retargeter& retargeter) {
      const Figures f = run(retargeter, observed, truth, poses);
      std::printf(
          "%-28s coefficient MAE %.4f over %zu solved shapes (worst %s %.4f), pose error mean %.2f p99 %.2f max %.2f "
          "deg (%d frames over 2), %.3f ms/frame, %d failures\n",
          label, f.mae, retargeter.solved().size(), f.worst_shape.c_str(), f.worst_shape_mae, f.pose_mean, f.pose_p99,
          f.pose_max, f.pose_over_2_degrees, f.ms_per_frame, f.failures);
    };
    report("no prior:", Retargeter(keys, options));
    std::error_code ec;
    if (std::filesystem::exists(prior_path, ec)) {
      const AnimationPrior prior = AnimationPrior::read(ModelFile::load(prior_path));
      report(("prior (w1 = " + std::to_string(options.prior_weight).substr(0, 4) + "):").c_str(),
             Retargeter(keys, options, prior));
      for (double w : {0.1, 0.5, 2.0}) {
        if (w == options.prior_weight) continue;
        RetargetOptions other = options;
        other.prior_weight = w;
        report(("prior (w1 = " + std::to_string(w).substr(0, 4) + "):").c_str(), Retargeter(keys, other, prior));
      }
    } else {
      std::printf("(no prior at %s: only the run without it)\n", prior_path.string().c_str());
    }
  } catch (const Error& e) {
    std::fprintf(stderr, "bench_retarget: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
