#include "facetrack/retarget/animation_prior_training.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/ml.hpp>
#include <random>

#include "facetrack/core/error.hpp"

namespace facetrack {

void AnimationPriorTrainingOptions::validate() const {
  if (components < 1) throw Error("prior training: components must be at least 1");
  if (history < 0 || history > 8) throw Error("prior training: history must be in [0, 8]");
  if (!(regularization > 0)) throw Error("prior training: regularization must be positive");
  if (max_iterations < 1) throw Error("prior training: max_iterations must be at least 1");
  if (max_samples < 0) throw Error("prior training: max_samples must be >= 0");
  if (!(history_noise >= 0)) throw Error("prior training: history_noise must be >= 0");
}

void SyntheticAnimationOptions::validate() const {
  if (!(fps > 0)) throw Error("synthetic animation: fps must be positive");
  if (!(mean_gap_seconds > 0)) throw Error("synthetic animation: mean_gap_seconds must be positive");
  if (!(talking_fraction >= 0 && talking_fraction < 1))
    throw Error("synthetic animation: talking_fraction must be in [0, 1)");
}

AnimationPrior train_animation_prior(const std::vector<Eigen::MatrixXd>& sequences,
                                     const std::vector<std::string>& names,
                                     const AnimationPriorTrainingOptions& options, std::string description) {
  options.validate();
  const auto m = static_cast<Eigen::Index>(names.size());
  if (m == 0) throw Error("prior training: no blendshape names");
  const Eigen::Index d = m * (options.history + 1);
  std::vector<std::pair<std::size_t, Eigen::Index>> windows;  // (sequence, last frame)
  for (std::size_t s = 0; s < sequences.size(); ++s) {
    if (sequences[s].cols() != m)
      throw Error("prior training: sequence " + std::to_string(s) + " has " + std::to_string(sequences[s].cols()) +
                  " columns for " + std::to_string(m) + " blendshapes");
    if (!sequences[s].allFinite())
      throw Error("prior training: sequence " + std::to_string(s) + " has non-finite values");
    for (Eigen::Index t = options.history; t < sequences[s].rows(); ++t) windows.emplace_back(s, t);
  }
  const std::size_t wanted = options.max_samples > 0
                                 ? std::min<std::size_t>(windows.size(), static_cast<std::size_t>(options.max_samples))
                                 : windows.size();
  if (wanted < static_cast<std::size_t>(10 * options.components))
    throw Error("prior training: " + std::to_string(windows.size()) + " samples are too few for " +
                std::to_string(options.components) + " components");
  cv::Mat samples(static_cast<int>(wanted), static_cast<int>(d), CV_64F);
  std::mt19937 rng(options.seed);
  std::normal_distribution<double> noise(0.0, options.history_noise);
  for (std::size_t i = 0; i < wanted; ++i) {
    // Evenly spaced, so that a long sequence is subsampled over its whole length.
    const auto& [s, t] = windows[i * windows.size() / wanted];
    double* row = samples.ptr<double>(static_cast<int>(i));
    for (int h = 0; h <= options.history; ++h)
      for (Eigen::Index j = 0; j < m; ++j)
        row[h * m + j] = sequences[s](t - h, j) + (h > 0 && options.history_noise > 0 ? noise(rng) : 0.0);
  }

  cv::theRNG().state = options.seed;  // cv::ml::EM initialises with k-means on theRNG()
  cv::Ptr<cv::ml::EM> em = cv::ml::EM::create();
  em->setClustersNumber(options.components);
  em->setCovarianceMatrixType(cv::ml::EM::COV_MAT_GENERIC);
  em->setTermCriteria(cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, options.max_iterations, 1e-6));
  if (!em->trainEM(samples)) throw Error("prior training: EM did not converge");

  const cv::Mat means = em->getMeans();
  const cv::Mat weights = em->getWeights();
  std::vector<cv::Mat> covs;
  em->getCovs(covs);
  std::vector<double> kept_weights;
  std::vector<Eigen::VectorXd> kept_means;
  std::vector<Eigen::MatrixXd> kept_covs;
  for (int k = 0; k < options.components; ++k) {
    const double w = weights.at<double>(0, k);
    if (!(w > 1e-6)) continue;  // an emptied component
    Eigen::VectorXd mean(d);
    Eigen::MatrixXd cov(d, d);
    for (Eigen::Index a = 0; a < d; ++a) {
      mean(a) = means.at<double>(k, static_cast<int>(a));
      for (Eigen::Index b = 0; b < d; ++b)
        cov(a, b) = covs[static_cast<std::size_t>(k)].at<double>(static_cast<int>(a), static_cast<int>(b));
    }
    cov = 0.5 * (cov + cov.transpose()).eval();
    cov.diagonal().array() += options.regularization;
    kept_weights.push_back(w);
    kept_means.push_back(std::move(mean));
    kept_covs.push_back(std::move(cov));
  }
  if (kept_weights.empty()) throw Error("prior training: EM left no component");
  return AnimationPrior(
      names, options.history,
      Eigen::Map<const Eigen::VectorXd>(kept_weights.data(), static_cast<Eigen::Index>(kept_weights.size())),
      std::move(kept_means), std::move(kept_covs), std::move(description));
}

namespace {

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// Attack 30%, hold 40%, release 30%, raised-cosine edges: smooth at both ends.
double envelope(double u) {
  constexpr double kPi = 3.14159265358979323846;
  if (u <= 0 || u >= 1) return 0;
  if (u < 0.3) return 0.5 * (1 - std::cos(kPi * u / 0.3));
  if (u < 0.7) return 1;
  return 0.5 * (1 + std::cos(kPi * (u - 0.7) / 0.3));
}

}  // namespace

namespace {

// One synthetic sequence being written: its random source and the bumps it adds. The random
// numbers are drawn in one fixed order, so that a seed gives the same sequence (and the shipped
// prior stays reproducible).
class AnimationSynthesis {
 public:
  AnimationSynthesis(const std::vector<std::string>& names, int frames, const SyntheticAnimationOptions& options)
      : names_(names),
        frames_(frames),
        options_(options),
        out_(Eigen::MatrixXd::Zero(frames, static_cast<Eigen::Index>(names.size()))),
        rng_(options.seed),
        dt_(1.0 / options.fps),
        duration_(frames * dt_) {}

  Eigen::MatrixXd run() {
    const SideGroups groups = side_groups();
    for (const auto& [stem, p] : groups.pairs) stem == "eyeBlink" ? blinks(p) : paired_motions(stem, p);
    for (Eigen::Index j : groups.singles) single_motions(j);
    const Eigen::Index jaw = index("jawOpen"), close = index("mouthClose");
    if (jaw >= 0) talking_jaw(jaw);
    if (close >= 0) mouth_close(close, jaw);
    baseline();
    if (jaw >= 0 && close >= 0) out_.col(close) = out_.col(close).cwiseMin(out_.col(jaw));
    return out_.cwiseMax(0.0).cwiseMin(1.0);
  }

 private:
  // Left/right pairs by name (stem -> (left, right), -1 where absent), and the unsided shapes.
  struct SideGroups {
    std::map<std::string, std::pair<Eigen::Index, Eigen::Index>> pairs;
    std::vector<Eigen::Index> singles;
  };

  SideGroups side_groups() const {
    SideGroups groups;
    auto pair_of = [&](const std::string& stem) -> std::pair<Eigen::Index, Eigen::Index>& {
      return groups.pairs.try_emplace(stem, Eigen::Index{-1}, Eigen::Index{-1}).first->second;
    };
    for (Eigen::Index j = 0; j < out_.cols(); ++j) {
      const std::string& n = names_[static_cast<std::size_t>(j)];
      if (n == "jawOpen" || n == "mouthClose") continue;  // their own motions below
      if (ends_with(n, "Left"))
        pair_of(n.substr(0, n.size() - 4)).first = j;
      else if (ends_with(n, "Right"))
        pair_of(n.substr(0, n.size() - 5)).second = j;
      else
        groups.singles.push_back(j);
    }
    return groups;
  }

  double uniform(double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng_); }
  double exponential(double mean) { return std::exponential_distribution<double>(1.0 / mean)(rng_); }

  Eigen::Index index(const std::string& name) const {
    const auto it = std::find(names_.begin(), names_.end(), name);
    return it == names_.end() ? -1 : static_cast<Eigen::Index>(it - names_.begin());
  }

  // A smooth rise and fall of `peak` over [start, start + length] seconds (kept where higher).
  void add_bump(Eigen::Index column, double start, double length, double peak) {
    if (column < 0) return;
    const int first = std::max(0, static_cast<int>(std::floor(start / dt_)));
    const int last = std::min(frames_ - 1, static_cast<int>(std::ceil((start + length) / dt_)));
    for (int f = first; f <= last; ++f)
      out_(f, column) = std::max(out_(f, column), peak * envelope((f * dt_ - start) / length));
  }

  // Both eyes together, every 1.5-6 s, for 0.15-0.35 s.
  void blinks(const std::pair<Eigen::Index, Eigen::Index>& p) {
    for (double t = uniform(0, 3); t < duration_; t += uniform(1.5, 6.0)) {
      const double length = uniform(0.15, 0.35), peak = uniform(0.8, 1.0);
      add_bump(p.first, t, length, peak);
      add_bump(p.second, t, length, std::min(1.0, peak * uniform(0.95, 1.05)));
      t += length;
    }
  }

  // Mostly both sides alike, sometimes one; jawLeft/Right and mouthLeft/Right are opposite
  // motions, never together.
  void paired_motions(const std::string& stem, const std::pair<Eigen::Index, Eigen::Index>& p) {
    const bool exclusive = stem == "jaw" || stem == "mouth";
    const double gap = options_.mean_gap_seconds;
    for (double t = exponential(gap); t < duration_; t += exponential(gap)) {
      const double length = uniform(0.4, 2.0), peak = uniform(0.15, 1.0);
      const bool left = uniform(0, 1) < 0.5;
      if (exclusive) {
        add_bump(left ? p.first : p.second, t, length, peak);
      } else if (uniform(0, 1) < 0.6) {
        add_bump(p.first, t, length, peak);
        add_bump(p.second, t, length, std::min(1.0, peak * uniform(0.85, 1.15)));
      } else {
        add_bump(left ? p.first : p.second, t, length, peak);
        add_bump(left ? p.second : p.first, t, length, peak * uniform(0.0, 0.3));
      }
      t += length;
    }
  }

  void single_motions(Eigen::Index j) {
    const double gap = options_.mean_gap_seconds;
    for (double t = exponential(gap); t < duration_; t += exponential(gap)) {
      const double length = uniform(0.4, 2.0);
      add_bump(j, t, length, uniform(0.15, 1.0));
      t += length;
    }
  }

  // Talking: bursts of syllables (sin^2 arcs of random height at 3-5 Hz) with pauses; and now
  // and then a wide open mouth (surprise, yawn).
  void talking_jaw(Eigen::Index jaw) {
    constexpr double kPi = 3.14159265358979323846;
    const double talk_mean = 2.5;
    const double pause_mean =
        options_.talking_fraction > 0 ? talk_mean * (1 - options_.talking_fraction) / options_.talking_fraction : 1e9;
    for (double t = exponential(pause_mean); t < duration_;) {
      const double end = t + exponential(talk_mean);
      while (t < end && t < duration_) {
        const double syllable = 1.0 / uniform(3.0, 5.0), height = uniform(0.08, 0.6);
        const int first = static_cast<int>(std::ceil(t / dt_));
        const int last = std::min(frames_ - 1, static_cast<int>(std::floor((t + syllable) / dt_)));
        for (int f = first; f <= last; ++f)
          out_(f, jaw) = std::max(out_(f, jaw), height * std::pow(std::sin(kPi * (f * dt_ - t) / syllable), 2));
        t += syllable;
      }
      t += exponential(pause_mean);
    }
    const double gap = 3 * options_.mean_gap_seconds;
    for (double t = exponential(gap); t < duration_; t += exponential(gap)) {
      const double length = uniform(0.5, 2.0);
      add_bump(jaw, t, length, uniform(0.5, 1.0));
      t += length;
    }
  }

  // A corrective of jawOpen: it closes the lips of an open jaw, never more.
  void mouth_close(Eigen::Index close, Eigen::Index jaw) {
    const double gap = options_.mean_gap_seconds;
    for (double t = exponential(gap); t < duration_; t += exponential(gap)) {
      const double length = uniform(0.4, 2.0);
      add_bump(close, t, length, uniform(0.1, 0.6));
      t += length;
    }
    if (jaw >= 0) out_.col(close) = out_.col(close).cwiseMin(out_.col(jaw));
  }

  // A small smooth baseline: faces are never perfectly still. AR(1) with a 1 s time constant and
  // a stationary deviation of 0.03, kept positive.
  void baseline() {
    const double phi = std::exp(-dt_ / 1.0), deviation = 0.03;
    std::normal_distribution<double> noise(0.0, deviation * std::sqrt(1 - phi * phi));
    for (Eigen::Index j = 0; j < out_.cols(); ++j) {
      double x = std::normal_distribution<double>(0.0, deviation)(rng_);
      for (int f = 0; f < frames_; ++f) {
        x = phi * x + noise(rng_);
        out_(f, j) += std::max(0.0, x);
      }
    }
  }

  const std::vector<std::string>& names_;
  const int frames_;
  const SyntheticAnimationOptions& options_;
  Eigen::MatrixXd out_;
  std::mt19937 rng_;
  const double dt_;
  const double duration_;
};

}  // namespace

Eigen::MatrixXd synthesize_animation(const std::vector<std::string>& names, int frames,
                                     const SyntheticAnimationOptions& options) {
  options.validate();
  return AnimationSynthesis(names, frames, options).run();
}

}  // namespace facetrack
