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

Eigen::MatrixXd synthesize_animation(const std::vector<std::string>& names, int frames,
                                     const SyntheticAnimationOptions& options) {
  options.validate();
  constexpr double kPi = 3.14159265358979323846;
  const auto m = static_cast<Eigen::Index>(names.size());
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(frames, m);
  std::mt19937 rng(options.seed);
  auto uniform = [&](double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); };
  auto exponential = [&](double mean) { return std::exponential_distribution<double>(1.0 / mean)(rng); };
  const double dt = 1.0 / options.fps;
  const double duration = frames * dt;
  auto add_bump = [&](Eigen::Index column, double start, double length, double peak) {
    if (column < 0) return;
    const int first = std::max(0, static_cast<int>(std::floor(start / dt)));
    const int last = std::min(frames - 1, static_cast<int>(std::ceil((start + length) / dt)));
    for (int f = first; f <= last; ++f)
      out(f, column) = std::max(out(f, column), peak * envelope((f * dt - start) / length));
  };
  auto index = [&](const std::string& name) -> Eigen::Index {
    const auto it = std::find(names.begin(), names.end(), name);
    return it == names.end() ? -1 : static_cast<Eigen::Index>(it - names.begin());
  };

  // Groups: left/right pairs by name (stem -> (left, right), -1 where absent), and singles.
  std::map<std::string, std::pair<Eigen::Index, Eigen::Index>> pairs;
  auto pair_of = [&](const std::string& stem) -> std::pair<Eigen::Index, Eigen::Index>& {
    return pairs.try_emplace(stem, Eigen::Index{-1}, Eigen::Index{-1}).first->second;
  };
  std::vector<Eigen::Index> singles;
  for (Eigen::Index j = 0; j < m; ++j) {
    const std::string& n = names[static_cast<std::size_t>(j)];
    if (n == "jawOpen" || n == "mouthClose") continue;  // special below
    if (ends_with(n, "Left"))
      pair_of(n.substr(0, n.size() - 4)).first = j;
    else if (ends_with(n, "Right"))
      pair_of(n.substr(0, n.size() - 5)).second = j;
    else
      singles.push_back(j);
  }

  for (const auto& [stem, p] : pairs) {
    if (stem == "eyeBlink") {
      for (double t = uniform(0, 3); t < duration; t += uniform(1.5, 6.0)) {
        const double length = uniform(0.15, 0.35), peak = uniform(0.8, 1.0);
        add_bump(p.first, t, length, peak);
        add_bump(p.second, t, length, std::min(1.0, peak * uniform(0.95, 1.05)));
        t += length;
      }
      continue;
    }
    // jawLeft/Right and mouthLeft/Right are opposite motions, never together.
    const bool exclusive = stem == "jaw" || stem == "mouth";
    for (double t = exponential(options.mean_gap_seconds); t < duration; t += exponential(options.mean_gap_seconds)) {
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
  for (Eigen::Index j : singles) {
    for (double t = exponential(options.mean_gap_seconds); t < duration; t += exponential(options.mean_gap_seconds)) {
      const double length = uniform(0.4, 2.0);
      add_bump(j, t, length, uniform(0.15, 1.0));
      t += length;
    }
  }

  const Eigen::Index jaw = index("jawOpen");
  if (jaw >= 0) {
    // Talking: bursts of syllables (sin^2 arcs of random height at 3-5 Hz), with pauses.
    const double talk_mean = 2.5;
    const double pause_mean =
        options.talking_fraction > 0 ? talk_mean * (1 - options.talking_fraction) / options.talking_fraction : 1e9;
    for (double t = exponential(pause_mean); t < duration;) {
      const double end = t + exponential(talk_mean);
      while (t < end && t < duration) {
        const double syllable = 1.0 / uniform(3.0, 5.0), height = uniform(0.08, 0.6);
        const int first = static_cast<int>(std::ceil(t / dt));
        const int last = std::min(frames - 1, static_cast<int>(std::floor((t + syllable) / dt)));
        for (int f = first; f <= last; ++f)
          out(f, jaw) = std::max(out(f, jaw), height * std::pow(std::sin(kPi * (f * dt - t) / syllable), 2));
        t += syllable;
      }
      t += exponential(pause_mean);
    }
    // And now and then a wide open mouth (surprise, yawn).
    for (double t = exponential(3 * options.mean_gap_seconds); t < duration;
         t += exponential(3 * options.mean_gap_seconds)) {
      const double length = uniform(0.5, 2.0);
      add_bump(jaw, t, length, uniform(0.5, 1.0));
      t += length;
    }
  }
  const Eigen::Index close = index("mouthClose");
  if (close >= 0) {
    for (double t = exponential(options.mean_gap_seconds); t < duration; t += exponential(options.mean_gap_seconds)) {
      const double length = uniform(0.4, 2.0);
      add_bump(close, t, length, uniform(0.1, 0.6));
      t += length;
    }
    // A corrective of jawOpen: it closes the lips of an open jaw, never more.
    if (jaw >= 0) out.col(close) = out.col(close).cwiseMin(out.col(jaw));
  }

  // A small smooth baseline: faces are never perfectly still. AR(1) with a 1 s time constant and
  // a stationary deviation of 0.03, kept positive.
  const double phi = std::exp(-dt / 1.0), deviation = 0.03;
  std::normal_distribution<double> noise(0.0, deviation * std::sqrt(1 - phi * phi));
  for (Eigen::Index j = 0; j < m; ++j) {
    double x = std::normal_distribution<double>(0.0, deviation)(rng);
    for (int f = 0; f < frames; ++f) {
      x = phi * x + noise(rng);
      out(f, j) += std::max(0.0, x);
    }
  }
  if (jaw >= 0 && close >= 0) out.col(close) = out.col(close).cwiseMin(out.col(jaw));
  return out.cwiseMax(0.0).cwiseMin(1.0);
}

}  // namespace facetrack
