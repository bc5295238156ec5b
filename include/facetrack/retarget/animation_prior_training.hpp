#pragma once
// Training the animation prior (a Gaussian mixture over h + 1 consecutive coefficient vectors)
// by EM (OpenCV's cv::ml::EM), and the synthetic coefficient sequences it is trained on until
// real retargeted sequences are available (docs/retargeting.md says how the shipped prior was
// made).

#include <Eigen/Core>
#include <string>
#include <vector>

#include "facetrack/retarget/animation_prior.hpp"

namespace facetrack {

struct AnimationPriorTrainingOptions {
  int components = 8;  // mixture components
  int history = 2;     // h: previous frames in each sample (the paper's 2)
  // Added to every covariance's diagonal after EM (variance, in coefficient units squared), so
  // that shapes that never moved in the data do not get a zero variance.
  double regularization = 1e-4;
  int max_iterations = 100;
  // Use at most this many samples (evenly spaced; 0: all). EM's cost grows with samples x
  // components x dimension^2.
  int max_samples = 20000;
  unsigned seed = 1;  // k-means initialisation
  // Standard deviation of Gaussian noise added to the history blocks (b_-1, ..., b_-h) of every
  // sample. At run time the history is the retargeter's own noisy estimates, not the truth; a
  // prior trained on clean histories trusts them too much (and extrapolates their noise).
  double history_noise = 0.03;

  void validate() const;  // throws Error
};

// sequences: each frames x m (one row per frame, columns in `names` order); every window of
// h + 1 consecutive frames is a sample (b_t, b_t-1, ..., b_t-h). Throws Error when there are
// fewer samples than 10 per component or the sizes disagree.
AnimationPrior train_animation_prior(const std::vector<Eigen::MatrixXd>& sequences,
                                     const std::vector<std::string>& names,
                                     const AnimationPriorTrainingOptions& options, std::string description);

struct SyntheticAnimationOptions {
  double fps = 30.0;
  // Mean pause between two activations of one blendshape (or left/right pair), seconds.
  double mean_gap_seconds = 4.0;
  // Fraction of the time spent talking (jawOpen oscillating at syllable rate).
  double talking_fraction = 0.4;
  unsigned seed = 1;

  void validate() const;  // throws Error
};

// A smooth coefficient sequence in [0, 1] (frames x names.size()), from a hand-written
// generative model of facial activity, keyed on ARKit names: every shape or left/right pair
// has sparse raised-cosine activations (symmetric with probability 0.6; jawLeft/Right and
// mouthLeft/Right never together); eyeBlink* blink together every 1.5-6 s; jawOpen follows
// syllable-rate talking bursts; mouthClose never exceeds jawOpen; a small smooth baseline
// everywhere. Names it does not know are treated as generic shapes.
Eigen::MatrixXd synthesize_animation(const std::vector<std::string>& names, int frames,
                                     const SyntheticAnimationOptions& options);

}  // namespace facetrack
