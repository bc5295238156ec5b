#pragma once
// Training a patch expert with one hidden layer of logistic units (private to
// facetrack_patches): the local neural field's neurons of CLNF (Baltrusaitis et al. 2013) without
// its spatial edge terms.
//
//     score(x) = sum_k v_k sigma(w_k . x + b_k) + c,      p(aligned | x) = sigma(score(x))
//
// over the rows x of normalised patch features (each channel's patch at zero mean and unit norm,
// as the linear experts see them), by Adam on the mean log-loss with weight decay. A linear
// template cannot say "an edge here and not there, whichever contrast"; a few such units can.

#include <Eigen/Core>
#include <vector>

namespace facetrack::detail {

struct NeuralExpertTraining {
  int hidden_units = 8;
  int epochs = 25;
  int batch_size = 256;
  double learning_rate = 0.03;    // Adam's step, halved over the last third of the epochs
  double weight_decay = 1e-4;     // L2 penalty on w and v (per sample of the mean loss)
  // Starting weights: w_k's entries drawn with this standard deviation (a unit-norm channel
  // patch then gives w_k . x of order sqrt(features / channels) times it).
  double initial_scale = 0.1;
};

struct NeuralExpertWeights {
  Eigen::MatrixXf hidden;        // features x units: w_k in column k
  Eigen::VectorXf hidden_bias;   // b_k
  Eigen::VectorXf output;        // v_k
  float output_bias = 0.0f;      // c
};

// The objective on a batch: the mean log-loss of rows `x` with labels `y` (0 or 1) plus
// decay / 2 (|w|^2 + |v|^2), and its gradient with respect to every parameter.
struct NeuralExpertGradients {
  double loss = 0.0;
  Eigen::MatrixXf hidden;
  Eigen::VectorXf hidden_bias, output;
  float output_bias = 0.0f;
};
NeuralExpertGradients neural_expert_gradients(const NeuralExpertWeights& net, const Eigen::MatrixXf& x,
                                              const Eigen::VectorXf& y, float decay);

// Rows of `features` with labels +1 / -1 (the linear SVM's convention). Deterministic for a seed.
NeuralExpertWeights train_neural_expert(const Eigen::MatrixXf& features, const std::vector<int>& labels,
                                        const NeuralExpertTraining& options, unsigned seed);

}  // namespace facetrack::detail
