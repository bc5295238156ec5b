#pragma once
// The animation prior of the paper's eq. 21: a Gaussian mixture N(b, b_-1, ..., b_-h) over the
// current coefficient vector and the h previous ones (h = 2 in the paper), over a named set of
// blendshapes. Stored in a model file section "ANIM" (layout in docs/model-format.md; the
// method in docs/retargeting.md).
//
// The retargeter needs -ln N as a function of the current b with the history fixed. A mixture
// is not a least-squares term, so it is minimised by majorisation: at the current b0, Jensen's
// inequality bounds -ln N(b) by the quadratic sum_k gamma_k(b0) * (-ln N_k(b | history)) + const,
// with gamma_k the responsibilities at b0; the bound touches -ln N at b0 (same value and
// gradient), so minimising it never increases -ln N. Each component's conditional given the
// history is precomputed; a missing history (the first frames, after a tracking loss) uses the
// marginal of the available blocks.

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "facetrack/core/section_tag.hpp"

namespace facetrack {

class ModelFile;

class AnimationPrior {
 public:
  AnimationPrior() = default;
  // weights: K; means: K vectors of m (h + 1), blocks ordered (b, b_-1, ..., b_-h); covariances:
  // K symmetric positive-definite matrices. Throws Error for inconsistent sizes or a covariance
  // that is not positive-definite.
  AnimationPrior(std::vector<std::string> names, int history, Eigen::VectorXd weights,
                 std::vector<Eigen::VectorXd> means, std::vector<Eigen::MatrixXd> covariances,
                 std::string description = {});

  bool empty() const { return names_.empty(); }
  const std::vector<std::string>& names() const { return names_; }
  int num_shapes() const { return static_cast<int>(names_.size()); }
  int history() const { return history_; }
  int num_components() const { return static_cast<int>(weights_.size()); }
  const Eigen::VectorXd& weights() const { return weights_; }
  const std::vector<Eigen::VectorXd>& means() const { return means_; }
  const std::vector<Eigen::MatrixXd>& covariances() const { return covariances_; }
  // How it was trained (data, command), for summaries.
  const std::string& description() const { return description_; }

  // -ln N(b, previous[0], ..., previous[p-1]) with p = previous.size() <= history() blocks of
  // history (the marginal over the missing ones).
  double negative_log_density(const Eigen::VectorXd& b, const std::vector<Eigen::VectorXd>& previous) const;

  // The quadratic 0.5 (b - centre)^T hessian (b - centre) + const that bounds -ln N from above
  // and touches it at b0 (see above).
  struct Quadratic {
    Eigen::MatrixXd hessian;
    Eigen::VectorXd centre;
  };
  Quadratic majorizer(const Eigen::VectorXd& b0, const std::vector<Eigen::VectorXd>& previous) const;

  static constexpr SectionTag kSectionTag = make_tag("ANIM");
  static constexpr std::uint32_t kSectionVersion = 1;
  void write(ModelFile& file) const;                  // section kSectionTag
  static AnimationPrior read(const ModelFile& file);  // throws Error if missing or malformed

 private:
  void precompute();

  // For p history blocks available: per component, the joint marginal of the first p + 1 blocks
  // (for the responsibilities) and the conditional of b given the p previous blocks.
  struct Conditional {
    Eigen::MatrixXd joint_precision_factor;  // L^-1 of the marginal covariance's Cholesky L
    double log_normaliser = 0.0;             // ln weight - 0.5 ln det(2 pi Sigma)
    Eigen::MatrixXd precision;               // of b | history
    Eigen::MatrixXd gain;                    // Sigma_bp Sigma_pp^-1
  };
  std::vector<std::vector<Conditional>> conditionals_;  // [p][k]
  Eigen::VectorXd log_responsibilities(const Eigen::VectorXd& x, int p) const;

  std::vector<std::string> names_;
  int history_ = 0;
  Eigen::VectorXd weights_;
  std::vector<Eigen::VectorXd> means_;
  std::vector<Eigen::MatrixXd> covariances_;
  std::string description_;
};

}  // namespace facetrack
