#include "linear_svm.hpp"

#include <linear.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdlib>
#include <mutex>

#include "facetrack/core/check.hpp"
#include "facetrack/core/error.hpp"

namespace facetrack::detail {

namespace {
void silent(const char*) {}
}  // namespace

LinearSvm train_linear_svm(const Eigen::MatrixXf& features, const std::vector<int>& labels, double cost,
                           unsigned seed) {
  static std::once_flag quiet;
  std::call_once(quiet, [] { set_print_string_function(&silent); });  // liblinear prints otherwise

  const int rows = static_cast<int>(features.rows());
  const int dims = static_cast<int>(features.cols());
  FACETRACK_CHECK(static_cast<int>(labels.size()) == rows);
  // liblinear wants sparse rows of (1-based index, value) ending in index -1; with a bias term
  // one more feature of value 1 precedes the terminator.
  std::vector<feature_node> nodes(static_cast<std::size_t>(rows) * (dims + 2));
  std::vector<feature_node*> x(rows);
  std::vector<double> y(rows);
  for (int r = 0; r < rows; ++r) {
    feature_node* row = &nodes[static_cast<std::size_t>(r) * (dims + 2)];
    for (int c = 0; c < dims; ++c) row[c] = {c + 1, features(r, c)};
    row[dims] = {dims + 1, 1.0};
    row[dims + 1] = {-1, 0.0};
    x[r] = row;
    y[r] = labels[r];
  }
  problem prob{};
  prob.l = rows;
  prob.n = dims + 1;
  prob.y = y.data();
  prob.x = x.data();
  prob.bias = 1.0;
  parameter param{};
  param.solver_type = L2R_L2LOSS_SVC_DUAL;
  param.eps = 0.1;
  param.C = cost;
  if (const char* problem_text = check_parameter(&prob, &param)) throw Error(std::string("liblinear: ") + problem_text);
  model* trained = nullptr;
  {
    static std::mutex solver;
    const std::lock_guard<std::mutex> alone(solver);
    std::srand(seed);
    trained = train(&prob, &param);
  }
  // liblinear's decision value is positive for its first label; make it positive for +1.
  int first_label = 1;
  get_labels(trained, &first_label);
  const double sign = first_label == 1 ? 1.0 : -1.0;
  LinearSvm svm;
  svm.weights.resize(dims);
  for (int c = 0; c < dims; ++c) svm.weights(c) = sign * trained->w[c];
  svm.bias = sign * trained->w[dims];
  free_and_destroy_model(&trained);
  return svm;
}

void fit_logistic(const std::vector<double>& x, const std::vector<int>& y, double& alpha, double& beta) {
  FACETRACK_CHECK(x.size() == y.size());
  alpha = 1.0;
  beta = 0.0;
  // A little ridge keeps Newton stable when the classes separate perfectly.
  constexpr double kRidge = 1e-6;
  for (int it = 0; it < 50; ++it) {
    Eigen::Vector2d g = Eigen::Vector2d::Zero();
    Eigen::Matrix2d h = Eigen::Matrix2d::Identity() * kRidge;
    for (std::size_t i = 0; i < x.size(); ++i) {
      const double p = 1.0 / (1.0 + std::exp(-(alpha * x[i] + beta)));
      const double e = p - y[i];
      g += e * Eigen::Vector2d(x[i], 1.0);
      const double w = std::max(p * (1.0 - p), 1e-12);
      h += w * Eigen::Vector2d(x[i], 1.0) * Eigen::RowVector2d(x[i], 1.0);
    }
    g += kRidge * Eigen::Vector2d(alpha, beta);
    const Eigen::Vector2d step = h.ldlt().solve(g);
    alpha -= step(0);
    beta -= step(1);
    if (step.norm() < 1e-8) break;
  }
}

}  // namespace facetrack::detail
