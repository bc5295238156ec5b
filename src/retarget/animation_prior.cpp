#include "facetrack/retarget/animation_prior.hpp"

#include <algorithm>

#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <cmath>

#include "facetrack/core/error.hpp"
#include "facetrack/core/model_file.hpp"

namespace facetrack {

namespace {
constexpr double kLog2Pi = 1.8378770664093453;
}  // namespace

AnimationPrior::AnimationPrior(std::vector<std::string> names, int history, Eigen::VectorXd weights,
                               std::vector<Eigen::VectorXd> means, std::vector<Eigen::MatrixXd> covariances,
                               std::string description)
    : names_(std::move(names)),
      history_(history),
      weights_(std::move(weights)),
      means_(std::move(means)),
      covariances_(std::move(covariances)),
      description_(std::move(description)) {
  const auto m = static_cast<Eigen::Index>(names_.size());
  if (m == 0) throw Error("animation prior: no blendshape names");
  if (history_ < 0 || history_ > 8) throw Error("animation prior: history must be in [0, 8]");
  const Eigen::Index d = m * (history_ + 1);
  if (weights_.size() == 0) throw Error("animation prior: no mixture components");
  if (means_.size() != static_cast<std::size_t>(weights_.size()) ||
      covariances_.size() != static_cast<std::size_t>(weights_.size()))
    throw Error("animation prior: component counts of weights, means and covariances differ");
  if ((weights_.array() <= 0).any() || !weights_.allFinite()) throw Error("animation prior: non-positive weight");
  weights_ /= weights_.sum();
  for (std::size_t k = 0; k < means_.size(); ++k) {
    if (means_[k].size() != d || covariances_[k].rows() != d || covariances_[k].cols() != d)
      throw Error("animation prior: component " + std::to_string(k) + " does not have dimension " + std::to_string(d) +
                  " (" + std::to_string(m) + " shapes x " + std::to_string(history_ + 1) + " frames)");
    if (!means_[k].allFinite() || !covariances_[k].allFinite())
      throw Error("animation prior: component " + std::to_string(k) + " has non-finite numbers");
  }
  precompute();
}

void AnimationPrior::precompute() {
  const auto m = static_cast<Eigen::Index>(names_.size());
  conditionals_.assign(static_cast<std::size_t>(history_ + 1), {});
  for (int p = 0; p <= history_; ++p) {
    const Eigen::Index d = m * (p + 1);
    for (std::size_t k = 0; k < means_.size(); ++k) {
      const Eigen::MatrixXd joint = covariances_[k].topLeftCorner(d, d);
      Eigen::LLT<Eigen::MatrixXd> llt(joint);
      if (llt.info() != Eigen::Success)
        throw Error("animation prior: covariance " + std::to_string(k) + " is not positive-definite");
      Conditional c;
      const Eigen::MatrixXd l = llt.matrixL();
      c.joint_precision_factor = l.triangularView<Eigen::Lower>().solve(Eigen::MatrixXd::Identity(d, d));
      c.log_normaliser = std::log(weights_(static_cast<Eigen::Index>(k))) - 0.5 * (static_cast<double>(d) * kLog2Pi) -
                         l.diagonal().array().log().sum();
      const Eigen::MatrixXd bb = joint.topLeftCorner(m, m);
      if (p == 0) {
        c.precision = bb.llt().solve(Eigen::MatrixXd::Identity(m, m));
        c.gain.resize(m, 0);
      } else {
        const Eigen::MatrixXd bp = joint.topRightCorner(m, d - m);
        const Eigen::MatrixXd pp = joint.bottomRightCorner(d - m, d - m);
        c.gain = pp.llt().solve(bp.transpose()).transpose();
        const Eigen::MatrixXd conditional = bb - c.gain * bp.transpose();
        c.precision = conditional.llt().solve(Eigen::MatrixXd::Identity(m, m));
      }
      c.precision = 0.5 * (c.precision + c.precision.transpose()).eval();
      conditionals_[static_cast<std::size_t>(p)].push_back(std::move(c));
    }
  }
}

Eigen::VectorXd AnimationPrior::log_responsibilities(const Eigen::VectorXd& x, int p) const {
  const auto d = x.size();
  Eigen::VectorXd log_p(num_components());
  for (int k = 0; k < num_components(); ++k) {
    const Conditional& c = conditionals_[static_cast<std::size_t>(p)][static_cast<std::size_t>(k)];
    const Eigen::VectorXd z =
        c.joint_precision_factor.triangularView<Eigen::Lower>() * (x - means_[static_cast<std::size_t>(k)].head(d));
    log_p(k) = c.log_normaliser - 0.5 * z.squaredNorm();
  }
  return log_p;
}

namespace {

Eigen::VectorXd stack(const Eigen::VectorXd& b, const std::vector<Eigen::VectorXd>& previous, int history) {
  const auto m = b.size();
  const auto p = static_cast<Eigen::Index>(std::min<std::size_t>(previous.size(), static_cast<std::size_t>(history)));
  Eigen::VectorXd x(m * (p + 1));
  x.head(m) = b;
  for (Eigen::Index i = 0; i < p; ++i) {
    if (previous[static_cast<std::size_t>(i)].size() != m)
      throw Error("animation prior: a history vector has the wrong size");
    x.segment(m * (i + 1), m) = previous[static_cast<std::size_t>(i)];
  }
  return x;
}

double log_sum_exp(const Eigen::VectorXd& v) {
  const double top = v.maxCoeff();
  return top + std::log((v.array() - top).exp().sum());
}

}  // namespace

double AnimationPrior::negative_log_density(const Eigen::VectorXd& b,
                                            const std::vector<Eigen::VectorXd>& previous) const {
  if (b.size() != num_shapes()) throw Error("animation prior: coefficient vector has the wrong size");
  const Eigen::VectorXd x = stack(b, previous, history_);
  const int p = static_cast<int>(x.size() / b.size()) - 1;
  return -log_sum_exp(log_responsibilities(x, p));
}

AnimationPrior::Quadratic AnimationPrior::majorizer(const Eigen::VectorXd& b0,
                                                    const std::vector<Eigen::VectorXd>& previous) const {
  if (b0.size() != num_shapes()) throw Error("animation prior: coefficient vector has the wrong size");
  const auto m = b0.size();
  const Eigen::VectorXd x = stack(b0, previous, history_);
  const int p = static_cast<int>(x.size() / m) - 1;
  const Eigen::VectorXd log_p = log_responsibilities(x, p);
  const Eigen::VectorXd gamma = (log_p.array() - log_sum_exp(log_p)).exp();
  Quadratic q;
  q.hessian = Eigen::MatrixXd::Zero(m, m);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(m);
  for (int k = 0; k < num_components(); ++k) {
    if (gamma(k) < 1e-12) continue;  // negligible, and it saves the products
    const Conditional& c = conditionals_[static_cast<std::size_t>(p)][static_cast<std::size_t>(k)];
    const Eigen::VectorXd& mean = means_[static_cast<std::size_t>(k)];
    Eigen::VectorXd centre = mean.head(m);
    if (p > 0) centre.noalias() += c.gain * (x.tail(x.size() - m) - mean.segment(m, x.size() - m));
    q.hessian.noalias() += gamma(k) * c.precision;
    rhs.noalias() += gamma(k) * (c.precision * centre);
  }
  q.centre = q.hessian.llt().solve(rhs);
  return q;
}

void AnimationPrior::write(ModelFile& file) const {
  ByteWriter out;
  out.u32(static_cast<std::uint32_t>(names_.size()));
  for (const auto& n : names_) out.string(n);
  out.u32(static_cast<std::uint32_t>(history_));
  out.matrix_f64(weights_);
  out.u32(static_cast<std::uint32_t>(means_.size()));
  for (std::size_t k = 0; k < means_.size(); ++k) {
    out.matrix_f64(means_[k]);
    out.matrix_f64(covariances_[k]);
  }
  out.string(description_);
  file.add(kSectionTag, kSectionVersion, out);
}

AnimationPrior AnimationPrior::read(const ModelFile& file) {
  ByteReader in = file.reader(kSectionTag, kSectionVersion);
  const std::uint32_t count = in.u32();
  if (count == 0 || count > 10000) in.fail("corrupt (bad blendshape count)");
  std::vector<std::string> names;
  for (std::uint32_t i = 0; i < count; ++i) {
    names.push_back(in.string());
    // Blendshape names are printable ASCII (they become CSV column names and messages).
    const std::string& name = names.back();
    if (name.empty() || !std::all_of(name.begin(), name.end(), [](char c) { return c > 0x20 && c < 0x7f; }))
      in.fail("corrupt (bad blendshape name)");
  }
  const std::uint32_t history = in.u32();
  if (history > 8) in.fail("corrupt (history " + std::to_string(history) + ")");
  const Eigen::MatrixXd weights = in.matrix_f64();
  const std::uint32_t components = in.u32();
  if (weights.cols() != 1 || weights.rows() != static_cast<Eigen::Index>(components))
    in.fail("corrupt (weights do not match the component count)");
  std::vector<Eigen::VectorXd> means;
  std::vector<Eigen::MatrixXd> covariances;
  for (std::uint32_t k = 0; k < components; ++k) {
    const Eigen::MatrixXd mean = in.matrix_f64();
    if (mean.cols() != 1) in.fail("corrupt (a mean is not a vector)");
    means.push_back(mean.col(0));
    covariances.push_back(in.matrix_f64());
  }
  std::string description = in.string();
  in.expect_end();
  try {
    return AnimationPrior(std::move(names), static_cast<int>(history), weights.col(0), std::move(means),
                          std::move(covariances), std::move(description));
  } catch (const Error& e) {
    in.fail(std::string("corrupt (") + e.what() + ")");
  }
}

}  // namespace facetrack
