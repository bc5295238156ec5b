#include "neural_expert.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "facetrack/core/check.hpp"

namespace facetrack::detail {

namespace {

// Adam's running moments of one parameter block.
struct AdamState {
  Eigen::ArrayXXf m, v;
  explicit AdamState(Eigen::Index rows = 0, Eigen::Index cols = 0)
      : m(Eigen::ArrayXXf::Zero(rows, cols)), v(Eigen::ArrayXXf::Zero(rows, cols)) {}
};

template <typename Parameter, typename Gradient>
void adam_step(Parameter& parameter, const Gradient& gradient, AdamState& state, float step, float correction1,
               float correction2) {
  constexpr float kBeta1 = 0.9f, kBeta2 = 0.999f, kEpsilon = 1e-8f;
  const Eigen::ArrayXXf g = gradient.array();
  state.m = kBeta1 * state.m + (1.0f - kBeta1) * g;
  state.v = kBeta2 * state.v + (1.0f - kBeta2) * g.square();
  const Eigen::ArrayXXf m_hat = state.m / correction1, v_hat = state.v / correction2;
  parameter.array() -= step * m_hat / (v_hat.sqrt() + kEpsilon);
}

// 1 / (1 + exp(-a)) elementwise (named apart from Eigen's own logistic, which rounds differently).
Eigen::ArrayXXf logistic_of(const Eigen::ArrayXXf& a) { return 1.0f / (1.0f + (-a).exp()); }

}  // namespace

NeuralExpertGradients neural_expert_gradients(const NeuralExpertWeights& net, const Eigen::MatrixXf& x,
                                              const Eigen::VectorXf& y, float decay) {
  const auto rows = static_cast<float>(x.rows());
  // Forward: the hidden units' activations, the score, the probability.
  const Eigen::ArrayXXf h = logistic_of(((x * net.hidden).rowwise() + net.hidden_bias.transpose()).array());
  const Eigen::ArrayXf score = (h.matrix() * net.output).array() + net.output_bias;
  const Eigen::ArrayXf p = 1.0f / (1.0f + (-score).exp());
  NeuralExpertGradients g;
  // log(1 + exp(-s)) for y = 1 and log(1 + exp(s)) for y = 0, without overflow.
  const Eigen::ArrayXf signed_score = (1.0f - 2.0f * y.array()) * score;
  g.loss = (signed_score.max(0.0f) + (-signed_score.abs()).exp().log1p()).sum() / rows +
           0.5 * decay * (net.hidden.squaredNorm() + net.output.squaredNorm());
  // Backward.
  const Eigen::VectorXf g_score = ((p - y.array()) / rows).matrix();
  g.output = h.matrix().transpose() * g_score + decay * net.output;
  g.output_bias = g_score.sum();
  const Eigen::MatrixXf g_activation = ((g_score * net.output.transpose()).array() * h * (1.0f - h)).matrix();
  g.hidden = x.transpose() * g_activation + decay * net.hidden;
  g.hidden_bias = g_activation.colwise().sum().transpose();
  return g;
}

namespace {

// The starting weights: small templates, output weights of order 1, no biases.
NeuralExpertWeights initial_weights(Eigen::Index features, int units, double scale, std::mt19937& rng) {
  std::normal_distribution<float> gauss(0.0f, static_cast<float>(scale)), output_gauss(0.0f, 1.0f);
  NeuralExpertWeights net;
  net.hidden = Eigen::MatrixXf::NullaryExpr(features, units, [&] { return gauss(rng); });
  net.hidden_bias = Eigen::VectorXf::Zero(units);
  net.output = Eigen::VectorXf::NullaryExpr(units, [&] { return output_gauss(rng); });
  return net;
}

}  // namespace

NeuralExpertWeights train_neural_expert(const Eigen::MatrixXf& features, const std::vector<int>& labels,
                                        const NeuralExpertTraining& options, unsigned seed) {
  const Eigen::Index n = features.rows(), d = features.cols();
  const int units = options.hidden_units;
  FACETRACK_CHECK(static_cast<Eigen::Index>(labels.size()) == n && n > 0 && units > 0);
  std::mt19937 rng(seed);
  NeuralExpertWeights net = initial_weights(d, units, options.initial_scale, rng);
  AdamState hidden_state(d, units), hidden_bias_state(units, 1), output_state(units, 1), output_bias_state(1, 1);
  std::vector<Eigen::Index> order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), Eigen::Index{0});
  const Eigen::Index batch = std::min<Eigen::Index>(options.batch_size, n);
  Eigen::MatrixXf x(batch, d);
  Eigen::VectorXf y(batch);
  long step_count = 0;
  for (int epoch = 0; epoch < options.epochs; ++epoch) {
    std::shuffle(order.begin(), order.end(), rng);
    const bool late = 3 * epoch >= 2 * options.epochs;
    const float rate = static_cast<float>(options.learning_rate) * (late ? 0.5f : 1.0f);
    for (Eigen::Index start = 0; start + batch <= n; start += batch) {
      for (Eigen::Index i = 0; i < batch; ++i) {
        const Eigen::Index row = order[static_cast<std::size_t>(start + i)];
        x.row(i) = features.row(row);
        y(i) = labels[static_cast<std::size_t>(row)] > 0 ? 1.0f : 0.0f;
      }
      const NeuralExpertGradients g =
          neural_expert_gradients(net, x, y, static_cast<float>(options.weight_decay));
      ++step_count;
      const float c1 = 1.0f - std::pow(0.9f, static_cast<float>(step_count));
      const float c2 = 1.0f - std::pow(0.999f, static_cast<float>(step_count));
      adam_step(net.hidden, g.hidden, hidden_state, rate, c1, c2);
      adam_step(net.hidden_bias, g.hidden_bias, hidden_bias_state, rate, c1, c2);
      adam_step(net.output, g.output, output_state, rate, c1, c2);
      Eigen::Matrix<float, 1, 1> bias(net.output_bias), g_bias(g.output_bias);
      adam_step(bias, g_bias, output_bias_state, rate, c1, c2);
      net.output_bias = bias(0);
    }
  }
  return net;
}

}  // namespace facetrack::detail
