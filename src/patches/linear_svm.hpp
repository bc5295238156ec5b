#pragma once
// A small wrapper over liblinear for dense binary problems (private to facetrack_patches).

#include <Eigen/Core>
#include <vector>

namespace facetrack::detail {

struct LinearSvm {
  Eigen::VectorXd weights;  // one per feature
  double bias = 0.0;
};

// Trains an L2-regularised, L2-loss linear SVM (liblinear's dual coordinate descent) on the
// rows of `features` with labels +1 / -1. Thread-safe, and reproducible: the solver's random
// coordinate order comes from the C library's global rand(), so each call seeds it with `seed`
// and solves alone (concurrent calls would interleave their draws in the threads' order).
LinearSvm train_linear_svm(const Eigen::MatrixXf& features, const std::vector<int>& labels, double cost, unsigned seed);

// Fits p(y = 1 | x) = 1 / (1 + exp(-(alpha x + beta))) by Newton's method on the log-loss.
void fit_logistic(const std::vector<double>& x, const std::vector<int>& y, double& alpha, double& beta);

}  // namespace facetrack::detail
