// Retargeting on synthetic truth, swept over what users have (docs/retargeting.md quotes it):
// faces of several sizes, landmark noise, the avatar's own face and other identities, a constant
// per-person landmark offset, several seeds; always with the neutral face found automatically,
// exactly as ft-track --avatar finds it (SequenceRetargeter).
//
// Each case is a make_synthetic_sequence() (synthetic_sequence.hpp): the synthetic expression
// generator's sequences (seeds the shipped prior was not trained on) on the user's face, under
// smooth head motion (yaw and pitch up to 30 degrees, roll up to 10) in a 640 x 480 image.
// Per case, averaged over the seeds:
// - MAE: mean |b - truth| over the solved shapes and frames;
// - still: the mean |b| over the (frame, shape) entries whose truth is 0 (false activity);
// - r: the mean Pearson correlation of b with the truth over the shapes that move;
// - ms: retargeting time per frame on one thread, the neutral calibration included.
//
//   build/bin/bench_retarget [--data DIR] [--iod 60,80,120] [--noise 0.25,0.5,1] [--seeds 3] ...
//   (`--help` lists every option; --quick runs only the bar cases)

#include <omp.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <map>
#include <string>
#include <vector>

#include "cli_options.hpp"
#include "facetrack/core/error.hpp"
#include "facetrack/core/model_file.hpp"
#include "facetrack/retarget/animation_prior.hpp"
#include "facetrack/retarget/avatar.hpp"
#include "facetrack/retarget/key_shapes.hpp"
#include "facetrack/retarget/retargeter.hpp"
#include "facetrack/retarget/landmark_smoothing.hpp"
#include "facetrack/retarget/sequence_retargeter.hpp"
#include "facetrack/retarget/synthetic_sequence.hpp"
#include "retarget_options.hpp"

using namespace facetrack;

namespace {

struct Case {
  double inter_ocular = 70;
  double noise = 0.5;
  SyntheticIdentity identity = SyntheticIdentity::Avatar;
  double offset = 0;

  std::string label() const {
    char text[128];
    std::snprintf(text, sizeof text, "iod %3.0f px  noise %.2f px  %-7s offset %.1f px", inter_ocular, noise,
                  identity == SyntheticIdentity::Avatar ? "avatar" : "random", offset);
    return text;
  }
};

// Per blendshape, over the seeds' frames: where a case's error is (--per-shape).
struct ShapeFigures {
  Eigen::ArrayXd abs_error, truth, estimate;  // sums of |b - truth|, truth and b
  Eigen::ArrayXd bias_when_moving;            // sum of b - truth over the entries whose truth is not 0
  Eigen::ArrayXi entries, moving_entries;

  void resize(Eigen::Index shapes) {
    for (Eigen::ArrayXd* a : {&abs_error, &truth, &estimate, &bias_when_moving}) a->setZero(shapes);
    entries.setZero(shapes);
    moving_entries.setZero(shapes);
  }
};

struct Figures {
  double mae = 0, still = 0, r = 0, ms = 0;
  int failures = 0;
  ShapeFigures shapes;
  Figures& operator+=(const Figures& o) {
    mae += o.mae, still += o.still, r += o.r, ms += o.ms, failures += o.failures;
    if (o.shapes.entries.size()) {
      if (!shapes.entries.size()) shapes.resize(o.shapes.entries.size());
      shapes.abs_error += o.shapes.abs_error, shapes.truth += o.shapes.truth, shapes.estimate += o.shapes.estimate;
      shapes.bias_when_moving += o.shapes.bias_when_moving;
      shapes.entries += o.shapes.entries, shapes.moving_entries += o.shapes.moving_entries;
    }
    return *this;
  }
};

double pearson(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  const Eigen::VectorXd da = a.array() - a.mean(), db = b.array() - b.mean();
  const double d = std::sqrt(da.squaredNorm() * db.squaredNorm());
  return d > 0 ? da.dot(db) / d : 0.0;
}

// The coefficients of every frame (NaN rows for frames without), in frame order.
Eigen::MatrixXd retarget_sequence(SequenceRetargeter& retargeter, const SyntheticSequence& sequence, int shapes) {
  Eigen::MatrixXd out = Eigen::MatrixXd::Constant(static_cast<Eigen::Index>(sequence.frames.size()), shapes, NAN);
  auto take = [&](const std::vector<FrameResult>& ready) {
    for (const auto& f : ready)
      if (f.coefficients.size() == static_cast<std::size_t>(shapes))
        out.row(f.frame) = Eigen::Map<const Eigen::RowVectorXd>(f.coefficients.data(), shapes);
  };
  for (const auto& frame : sequence.frames) take(retargeter.push(frame));
  take(retargeter.finish());
  return out;
}

Figures score(const Eigen::MatrixXd& estimate, const Eigen::MatrixXd& truth, const std::vector<int>& solved) {
  Figures f;
  double abs_sum = 0, still_sum = 0;
  long entries = 0, still_entries = 0;
  int moving = 0;
  f.shapes.resize(estimate.cols());
  std::vector<Eigen::Index> rows;
  for (Eigen::Index t = 0; t < estimate.rows(); ++t)
    if (std::isfinite(estimate(t, 0))) rows.push_back(t);
  f.failures = static_cast<int>(estimate.rows()) - static_cast<int>(rows.size());
  for (int j : solved) {
    Eigen::VectorXd e(static_cast<Eigen::Index>(rows.size())), g(e.size());
    for (std::size_t k = 0; k < rows.size(); ++k) {
      e(static_cast<Eigen::Index>(k)) = estimate(rows[k], j);
      g(static_cast<Eigen::Index>(k)) = truth(rows[k], j);
      const double b = e(static_cast<Eigen::Index>(k)), truth = g(static_cast<Eigen::Index>(k));
      abs_sum += std::abs(b - truth);
      ++entries;
      f.shapes.abs_error(j) += std::abs(b - truth), f.shapes.truth(j) += truth, f.shapes.estimate(j) += b;
      ++f.shapes.entries(j);
      if (truth == 0.0) {
        still_sum += std::abs(b);
        ++still_entries;
      } else {
        f.shapes.bias_when_moving(j) += b - truth;
        ++f.shapes.moving_entries(j);
      }
    }
    const double spread = std::sqrt((g.array() - g.mean()).square().mean());
    if (spread > 0.02) {
      f.r += pearson(e, g);
      ++moving;
    }
  }
  f.mae = entries ? abs_sum / entries : NAN;
  f.still = still_entries ? still_sum / still_entries : 0.0;
  f.r = moving ? f.r / moving : NAN;
  return f;
}

struct Setup {
  Avatar avatar;
  LandmarkModel3D landmark_model;
  AnimationPrior prior;
  SequenceRetargetOptions options;
  int frames = 900;
  int seeds = 3;
  unsigned first_seed = 1001;
  ExpressionTransfer transfer = ExpressionTransfer::Displacement;
  // Key shapes from the true neutral face instead of the automatic calibration: what the solve
  // alone can do.
  bool true_neutral = false;
  bool per_shape = false;  // print each case's error by shape
};

// The coefficients of every frame from key shapes made on the true neutral face (the landmarks
// smoothed as SequenceRetargeter would).
Eigen::MatrixXd retarget_with_true_neutral(const Setup& setup, const SyntheticSequence& sequence) {
  Retargeter retargeter(make_key_shapes(setup.avatar, sequence.user_neutral,
                                        key_shape_options_for(setup.options, setup.avatar, setup.landmark_model)),
                        setup.options.retarget, setup.prior);
  Eigen::MatrixXd out(static_cast<Eigen::Index>(sequence.frames.size()), setup.avatar.num_blendshapes());
  auto solve = [&](const std::vector<SmoothedFrame>& ready) {
    for (const auto& f : ready) {
      const RetargetResult r = retargeter.fit(f.smoothed);
      if (r.success)
        out.row(f.frame.frame) = r.coefficients.transpose();
      else
        out.row(f.frame.frame).setConstant(NAN);
    }
  };
  LandmarkSmoother smoother(setup.options.smoothing);
  for (const auto& frame : sequence.frames) solve(smoother.push(frame));
  solve(smoother.finish());
  return out;
}

Figures run_case(const Setup& setup, const Case& c) {
  Figures sum;
  for (int s = 0; s < setup.seeds; ++s) {
    SyntheticSequenceOptions synthetic;
    synthetic.frames = setup.frames;
    synthetic.inter_ocular = c.inter_ocular;
    synthetic.noise = c.noise;
    synthetic.person_offset = c.offset;
    synthetic.identity = c.identity;
    synthetic.transfer = setup.transfer;
    synthetic.still_prefixes = setup.options.retarget.excluded_prefixes;
    synthetic.seed = setup.first_seed + static_cast<unsigned>(s);
    const SyntheticSequence sequence = make_synthetic_sequence(setup.avatar, setup.landmark_model, synthetic);
    SequenceRetargeter retargeter(setup.avatar, setup.landmark_model, setup.prior, setup.options);
    // Processor time, not wall time: the figure holds on a loaded machine, and it counts every
    // thread the solve uses (the bar is for one).
    const std::clock_t start = std::clock();
    const Eigen::MatrixXd estimate = setup.true_neutral
                                         ? retarget_with_true_neutral(setup, sequence)
                                         : retarget_sequence(retargeter, sequence, setup.avatar.num_blendshapes());
    const double ms = 1000.0 * static_cast<double>(std::clock() - start) / CLOCKS_PER_SEC;
    std::vector<int> solved;
    for (int j = 0; j < setup.avatar.num_blendshapes(); ++j) {
      const std::string& name = setup.avatar.names()[static_cast<std::size_t>(j)];
      const auto& excluded = setup.options.retarget.excluded_prefixes;
      if (std::none_of(excluded.begin(), excluded.end(),
                       [&](const std::string& p) { return !p.empty() && name.rfind(p, 0) == 0; }))
        solved.push_back(j);
    }
    Figures f = score(estimate, sequence.coefficients, solved);
    f.ms = ms / setup.frames;
    sum += f;
  }
  const double n = setup.seeds;
  sum.mae /= n, sum.still /= n, sum.r /= n, sum.ms /= n;
  return sum;
}

void print(const Case& c, const Figures& f) {
  std::printf("%s   MAE %.4f  still %.4f  r %.3f  %.3f ms/frame%s\n", c.label().c_str(), f.mae, f.still, f.r, f.ms,
              f.failures ? ("  (" + std::to_string(f.failures) + " frames without coefficients)").c_str() : "");
  std::fflush(stdout);
}

// Each shape's share of the case's error, the largest first: where to look next.
void print_per_shape(const Setup& setup, const ShapeFigures& s) {
  const double total = s.abs_error.sum();
  std::vector<int> order;
  for (int j = 0; j < static_cast<int>(s.entries.size()); ++j)
    if (s.entries(j) > 0) order.push_back(j);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return s.abs_error(a) > s.abs_error(b); });
  std::printf("    %-20s %6s %6s %7s %7s %7s %8s\n", "shape", "share", "MAE", "truth", "mean b", "moving",
              "bias(mv)");
  for (int j : order) {
    const double n = s.entries(j);
    std::printf("    %-20s %5.1f%% %6.3f %7.3f %7.3f %6.0f%% %8.3f\n",
                setup.avatar.names()[static_cast<std::size_t>(j)].c_str(), 100 * s.abs_error(j) / total,
                s.abs_error(j) / n, s.truth(j) / n, s.estimate(j) / n, 100 * s.moving_entries(j) / n,
                s.moving_entries(j) ? s.bias_when_moving(j) / s.moving_entries(j) : 0.0);
  }
}

// The three synthetic bars of the animation issue, at 70 px between the eyes.
void run_bars(const Setup& setup) {
  struct Bar {
    Case c;
    double limit;
  };
  const Bar bars[] = {{{70, 0.5, SyntheticIdentity::Avatar, 0}, 0.04},
                      {{70, 1.0, SyntheticIdentity::Random, 0}, 0.06},
                      {{70, 0.5, SyntheticIdentity::Random, 1.0}, 0.045}};
  std::printf("bars (MAE at most the limit):\n");
  for (const Bar& bar : bars) {
    const Figures f = run_case(setup, bar.c);
    std::printf("  %s   MAE %.4f (bar %.3f: %s)  still %.4f  r %.3f  %.3f ms/frame\n", bar.c.label().c_str(), f.mae,
                bar.limit, f.mae <= bar.limit ? "met" : "NOT met", f.still, f.r, f.ms);
    if (setup.per_shape) print_per_shape(setup, f.shapes);
    std::fflush(stdout);
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench_retarget: retargeting accuracy and speed on synthetic truth, swept (docs/retargeting.md)"};
  std::filesystem::path root = apps::shared_data_root();
  std::filesystem::path prior_path = "models/animation-prior.ftm";
  std::vector<double> iods = {60, 80, 120}, noises = {0.25, 0.5, 1.0}, offsets = {0.0, 1.0};
  std::vector<std::string> identities = {"avatar", "random"};
  bool quick = false, no_prior = false, deformation = false;
  Setup setup;
  app.add_option("--data", root, "The shared data root ($FACETRACK_DATA, else ../shared)")->capture_default_str();
  app.add_option("--prior", prior_path, "Animation prior")->capture_default_str();
  app.add_flag("--no-prior", no_prior, "Retarget without the animation prior");
  app.add_option("--iod", iods, "Inter-ocular distances to sweep, pixels")->delimiter(',')->capture_default_str();
  app.add_option("--noise", noises, "Landmark noise levels to sweep, pixels")->delimiter(',')->capture_default_str();
  app.add_option("--offsets", offsets, "Per-person offsets to sweep (std per coordinate), pixels")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--identities", identities, "Identities to sweep: avatar, random")
      ->delimiter(',')
      ->check(CLI::IsMember({"avatar", "random"}))
      ->capture_default_str();
  app.add_flag("--deformation-transfer", deformation,
               "Give other identities the avatar's expressions by deformation transfer (default: its displacements)");
  app.add_option("--frames", setup.frames, "Frames per sequence")
      ->check(CLI::Range(200, 1000000))
      ->capture_default_str();
  app.add_option("--seeds", setup.seeds, "Sequences per case")->check(CLI::Range(1, 100))->capture_default_str();
  app.add_option("--first-seed", setup.first_seed, "Seed of the first sequence")->capture_default_str();
  app.add_flag("--true-neutral", setup.true_neutral,
               "Make the key shapes on the true neutral face instead of calibrating (what the solve alone does)");
  app.add_flag("--quick", quick, "Only the three bar cases at 70 px");
  app.add_flag("--per-shape", setup.per_shape, "Print each case's error by blendshape, the largest share first");
  // The animation options as ft-track and ft-retarget bind them (one binding).
  apps::add_retarget_options(app, setup.options, "Animation");
  CLI11_PARSE(app, argc, argv);
  // One thread, as the bar says: Eigen's products would otherwise hand work to OpenMP's threads,
  // whose spin-waiting counts in the processor time (6.3 ms a frame at 2 threads for 1.4 ms of
  // work on the loaded 2-core machine).
  omp_set_num_threads(1);
  try {
    const auto ict = root / "avatars" / "ict-face";
    setup.avatar = load_avatar(ict / "ict-face.glb");
    setup.landmark_model = LandmarkModel3D::load(ict / "ibug68_mean_neutral.txt", ict / "ibug68_identity_basis.txt");
    if (!no_prior) setup.prior = AnimationPrior::read(ModelFile::load(prior_path));
    setup.transfer = deformation ? ExpressionTransfer::Deformation : ExpressionTransfer::Displacement;
    setup.options.validate();

    const KeyShapes self = make_key_shapes(setup.avatar, setup.avatar.landmark_neutral());
    double transfer_error = 0;
    for (int j = 0; j < setup.avatar.num_blendshapes(); ++j)
      transfer_error = std::max(
          transfer_error,
          (self.deltas[static_cast<std::size_t>(j)] - setup.avatar.landmark_delta(j)).rowwise().norm().maxCoeff());
    std::printf("bench_retarget: %d frames a sequence at 30 fps, %d seeds from %u, %s prior, %s expressions\n",
                setup.frames, setup.seeds, setup.first_seed, no_prior ? "no" : "with the",
                deformation ? "deformation-transferred" : "displaced");
    std::printf("deformation transfer of the avatar onto itself: max landmark error %.2e cm\n", transfer_error);
    run_bars(setup);
    if (quick) return 0;
    std::printf("sweep:\n");
    Figures total;
    int cases = 0;
    for (double iod : iods)
      for (double noise : noises)
        for (const auto& identity : identities)
          for (double offset : offsets) {
            const Case c{iod, noise, identity == "avatar" ? SyntheticIdentity::Avatar : SyntheticIdentity::Random,
                         offset};
            const Figures f = run_case(setup, c);
            std::printf("  ");
            print(c, f);
            if (setup.per_shape) print_per_shape(setup, f.shapes);
            total += f;
            ++cases;
          }
    std::printf("mean over the %d cases: MAE %.4f  still %.4f  r %.3f  %.3f ms/frame\n", cases, total.mae / cases,
                total.still / cases, total.r / cases, total.ms / cases);
  } catch (const Error& e) {
    std::fprintf(stderr, "bench_retarget: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
