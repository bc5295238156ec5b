#include "facetrack/retarget/landmark_model_3d.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>

#include "facetrack/core/error.hpp"
#include "facetrack/core/input_file.hpp"
#include "facetrack/core/landmarks.hpp"
#include "facetrack/retarget/pose_fit.hpp"

namespace fs = std::filesystem;

namespace facetrack {

namespace {

constexpr int kPoints = 68;
constexpr double kDegrees = 57.29577951308232;  // per radian

// The weighted RMS distance between two shapes' points, in pixels.
double weighted_rms(const Shape2D& a, const Shape2D& b, const Eigen::VectorXd& weights) {
  return std::sqrt((weights.asDiagonal() * (a - b).rowwise().squaredNorm()).sum() / weights.sum());
}

// The numbers of each non-comment, non-blank line.
std::vector<std::vector<double>> read_rows(const fs::path& path, std::vector<std::size_t>& line_numbers) {
  require_regular_file(path, "3D landmark model file");
  std::ifstream in(path);
  if (!in) throw Error(path.string() + ": cannot open");
  std::vector<std::vector<double>> rows;
  std::string line;
  std::size_t number = 0;
  while (std::getline(in, line)) {
    ++number;
    line = line.substr(0, line.find('#'));
    std::istringstream fields(line);
    std::vector<double> values;
    std::string token;
    while (fields >> token) {
      try {
        std::size_t used = 0;
        values.push_back(std::stod(token, &used));
        if (used != token.size()) throw std::invalid_argument(token);
      } catch (const std::exception&) {
        throw Error(path.string() + ":" + std::to_string(number) + ": '" + token + "' is not a number");
      }
    }
    if (values.empty()) continue;
    rows.push_back(std::move(values));
    line_numbers.push_back(number);
  }
  return rows;
}

}  // namespace

void LandmarkFitOptions::validate() const {
  if (iterations < 1) throw Error("landmark fit: iterations must be at least 1");
  if (max_modes < 0) throw Error("landmark fit: max_modes must be >= 0");
  if (!(landmark_noise > 0)) throw Error("landmark fit: landmark_noise must be positive");
  weights.validate();
}

void NeutralFrameOptions::validate() const {
  if (!(search_seconds > 0)) throw Error("neutral frame: search_seconds must be positive");
  if (!(max_rotation_degrees > 0)) throw Error("neutral frame: max_rotation_degrees must be positive");
  if (!(rotation_penalty >= 0)) throw Error("neutral frame: rotation_penalty must be >= 0");
  if (fitted_candidates < 1) throw Error("neutral frame: fitted_candidates must be at least 1");
}

LandmarkModel3D::LandmarkModel3D(Points3D mean, Eigen::MatrixXd basis)
    : mean_(std::move(mean)), basis_(std::move(basis)) {
  if (mean_.rows() != kPoints)
    throw Error("3D landmark model: the mean has " + std::to_string(mean_.rows()) + " points (68 expected)");
  if (basis_.rows() != 3 * kPoints) throw Error("3D landmark model: basis rows are not 68 x 3");
}

LandmarkModel3D LandmarkModel3D::load(const fs::path& mean_file, const fs::path& basis_file) {
  Points3D mean = read_landmarks_3d(mean_file);
  std::vector<std::size_t> lines;
  const auto basis_rows = read_rows(basis_file, lines);
  if (basis_rows.empty()) throw Error(basis_file.string() + ": no identity modes");
  Eigen::MatrixXd basis(3 * kPoints, static_cast<Eigen::Index>(basis_rows.size()));
  for (std::size_t k = 0; k < basis_rows.size(); ++k) {
    if (basis_rows[k].size() != 3 * kPoints)
      throw Error(basis_file.string() + ":" + std::to_string(lines[k]) + ": " + std::to_string(basis_rows[k].size()) +
                  " values (a mode has 68 x 3 = 204)");
    basis.col(static_cast<Eigen::Index>(k)) = Eigen::Map<const Eigen::VectorXd>(basis_rows[k].data(), 3 * kPoints);
  }
  return LandmarkModel3D(std::move(mean), std::move(basis));
}

Points3D LandmarkModel3D::instance(const Eigen::VectorXd& identity) const {
  Points3D shape = mean_;
  if (identity.size() > 0) {
    const Eigen::VectorXd offset = basis_.leftCols(identity.size()) * identity;
    shape += Eigen::Map<const Points3D>(offset.data(), kPoints, 3);
  }
  return shape;
}

LandmarkFit LandmarkModel3D::fit(const Shape2D& shape, const LandmarkFitOptions& options) const {
  options.validate();
  if (shape.rows() != kPoints)
    throw Error("3D landmark fit: the shape has " + std::to_string(shape.rows()) + " points");
  const int modes = options.max_modes > 0 ? std::min(options.max_modes, num_modes()) : num_modes();
  const Eigen::VectorXd w = options.weights.per_landmark();
  const double iod = ibug68::inter_ocular_distance(shape);
  const double ridge = std::pow(options.landmark_noise * iod, 2);

  LandmarkFit fit;
  fit.identity = Eigen::VectorXd::Zero(modes);
  fit.shape = mean_;
  fit.pose = initial_pose(fit.shape, shape, w);
  for (int it = 0; it < options.iterations; ++it) {
    fit.pose = fit_pose(fit.shape, shape, w, fit.pose, 10).pose;
    // Identity with the pose fixed: min sum_i w_i |J_i a + r0_i|^2 + ridge |a|^2, with the
    // points' J_i (2 x modes) stacked and weighted by sqrt(w_i), so that the normal equations
    // are one matrix product rather than 68 small ones.
    const Eigen::Matrix<double, 2, 3> rows = fit.pose.scale * fit.pose.model_rotation().topRows<2>();
    Eigen::MatrixXd j(2 * kPoints, modes);
    Eigen::VectorXd r0(2 * kPoints);
    for (int i = 0; i < kPoints; ++i) {
      const double root = std::sqrt(w(i));
      j.middleRows<2>(2 * i).noalias() = root * rows * basis_.block(3 * i, 0, 3, modes);
      r0.segment<2>(2 * i) =
          root * (rows * mean_.row(i).transpose() + fit.pose.translation - shape.row(i).transpose());
    }
    Eigen::MatrixXd jtj = ridge * Eigen::MatrixXd::Identity(modes, modes);
    jtj.selfadjointView<Eigen::Lower>().rankUpdate(j.transpose());
    fit.identity = jtj.selfadjointView<Eigen::Lower>().ldlt().solve(-(j.transpose() * r0));
    fit.shape = instance(fit.identity);
  }
  fit.pose = fit_pose(fit.shape, shape, w, fit.pose, 10).pose;
  const Shape2D projected = fit.pose.project(fit.shape);
  fit.residual = weighted_rms(projected, shape, w) / iod;
  return fit;
}

ModelDistance distance_from_model(const LandmarkModel3D& model, const Points3D& shape, double landmark_noise) {
  if (shape.rows() != kPoints || model.mean().rows() != kPoints)
    throw Error("distance from the 3D landmark model: the shape has " + std::to_string(shape.rows()) + " points");
  const Eigen::Matrix4d to_model = Eigen::umeyama(shape.transpose(), model.mean().transpose(), true);
  const Points3D aligned =
      ((to_model.topLeftCorner<3, 3>() * shape.transpose()).colwise() + to_model.topRightCorner<3, 1>()).transpose();
  const Points3D offset = aligned - model.mean();
  const double iod = (model.mean().row(36) - model.mean().row(45)).norm();  // the outer eye corners
  const Eigen::MatrixXd& basis = model.basis();
  Eigen::VectorXd identity = Eigen::VectorXd::Zero(basis.cols());
  if (basis.cols() > 0) {
    Eigen::MatrixXd normal = std::pow(landmark_noise * iod, 2) * Eigen::MatrixXd::Identity(basis.cols(), basis.cols());
    normal.selfadjointView<Eigen::Lower>().rankUpdate(basis.transpose());
    identity = normal.selfadjointView<Eigen::Lower>().ldlt().solve(
        basis.transpose() * Eigen::Map<const Eigen::VectorXd>(offset.data(), offset.size()));
  }
  const Points3D unexplained = aligned - model.instance(identity);
  ModelDistance out;
  out.residual = std::sqrt(unexplained.rowwise().squaredNorm().mean()) / iod;
  out.scale = std::cbrt(to_model.topLeftCorner<3, 3>().determinant());
  return out;
}

Points3D lift_to_3d(const Shape2D& image, const Points3D& model_points, const WeakPerspectivePose& pose) {
  if (image.rows() != model_points.rows() || image.cols() != 2)
    throw Error("lift to 3D: " + std::to_string(image.rows()) + " image points for " +
                std::to_string(model_points.rows()) + " model points");
  if (!(pose.scale > 0)) throw Error("lift to 3D: the pose's scale must be positive");
  // image = s (M p)_xy + t with M = R F a rotation: in camera axes q = M p, q_xy from the image
  // and q_z from the model point, and back p = M^T q.
  const Eigen::Matrix3d m = pose.model_rotation();
  Points3D lifted(model_points.rows(), 3);
  for (Eigen::Index i = 0; i < model_points.rows(); ++i) {
    Eigen::Vector3d q = m * model_points.row(i).transpose();
    q.head<2>() = (image.row(i).transpose() - pose.translation) / pose.scale;
    lifted.row(i) = (m.transpose() * q).transpose();
  }
  return lifted;
}

namespace {

// What a frame would score as the neutral frame: the fit's residual (an expression the identity
// model cannot explain) + the inner lips' opening + the rotation penalty; also the rotation test.
struct NeutralScore {
  double score = 0.0;
  bool near_frontal = false;
};

NeutralScore neutral_score(const Shape2D& shape, const WeakPerspectivePose& pose, double residual,
                           const NeutralFrameOptions& options) {
  const double yaw = std::abs(pose.rotation.y()) * kDegrees;
  const double pitch = std::abs(pose.rotation.x()) * kDegrees;
  const double iod = ibug68::inter_ocular_distance(shape);
  const double mouth = ((shape.row(61) - shape.row(67)).norm() + (shape.row(62) - shape.row(66)).norm() +
                        (shape.row(63) - shape.row(65)).norm()) /
                       (3.0 * iod);
  const double angle = rotation_distance(pose.rotation, Eigen::Vector3d::Zero()) * kDegrees;
  return {residual + mouth + options.rotation_penalty * angle, std::max(yaw, pitch) <= options.max_rotation_degrees};
}

// The pose and weighted RMS residual (/ inter-ocular) of the model's mean face: a frame's score
// without the identity fit, which costs an order of magnitude more.
NeutralScore rough_neutral_score(const Shape2D& shape, const LandmarkModel3D& model, const Eigen::VectorXd& weights,
                                 const NeutralFrameOptions& options) {
  const PoseFitResult fit = fit_pose(model.mean(), shape, weights, initial_pose(model.mean(), shape, weights), 10);
  const double residual =
      weighted_rms(fit.pose.project(model.mean()), shape, weights) / ibug68::inter_ocular_distance(shape);
  return neutral_score(shape, fit.pose, residual, options);
}

double median_confidence(const std::vector<FrameResult>& frames, const std::vector<std::size_t>& pool) {
  std::vector<double> confidences;
  for (std::size_t i : pool) confidences.push_back(frames[i].confidence);
  std::nth_element(confidences.begin(), confidences.begin() + static_cast<long>(confidences.size() / 2),
                   confidences.end());
  return confidences[confidences.size() / 2];
}

// The best frame of `pool`: the confident ones (at least the median confidence) near-frontal
// by the mean face's pose are the candidates; the `fitted_candidates` of them that score best
// so are fitted with the identity model, and the best of those by its score is the choice.
NeutralFrameChoice pick_neutral_frame(const std::vector<FrameResult>& frames, const std::vector<std::size_t>& pool,
                                      bool limit_rotation, const LandmarkModel3D& model,
                                      const NeutralFrameOptions& options, const LandmarkFitOptions& fit_options) {
  NeutralFrameChoice best;
  if (pool.empty()) return best;  // no candidates (a window of non-finite times)
  const double median = median_confidence(frames, pool);
  const Eigen::VectorXd weights = fit_options.weights.per_landmark();
  std::vector<std::pair<double, std::size_t>> rough;  // (score, index into frames)
  for (std::size_t i : pool) {
    if (frames[i].confidence < median) continue;
    const NeutralScore s = rough_neutral_score(frames[i].shape, model, weights, options);
    if (limit_rotation && !s.near_frontal) continue;
    best.candidate_indices.push_back(i);
    rough.emplace_back(s.score, i);
  }
  best.candidates = static_cast<int>(best.candidate_indices.size());
  std::sort(rough.begin(), rough.end());
  best.score = std::numeric_limits<double>::infinity();
  int fitted = 0;  // near-frontal by their own fit too (the mean face's pose may say otherwise)
  for (std::size_t k = 0; k < rough.size() && fitted < options.fitted_candidates; ++k) {
    const FrameResult& f = frames[rough[k].second];
    LandmarkFit fit = model.fit(f.shape, fit_options);
    const NeutralScore s = neutral_score(f.shape, fit.pose, fit.residual, options);
    if (limit_rotation && !s.near_frontal) continue;
    ++fitted;
    if (!(s.score < best.score)) continue;
    best.score = s.score;
    best.index = rough[k].second;
    best.frame = f.frame;
    best.fit = std::move(fit);
  }
  if (fitted == 0) {  // none near-frontal when fitted: no candidates after all
    best.candidates = 0;
    best.candidate_indices.clear();
  }
  return best;
}

}  // namespace

NeutralFrameChoice choose_neutral_frame(const std::vector<FrameResult>& frames, const LandmarkModel3D& model,
                                        const NeutralFrameOptions& options, const LandmarkFitOptions& fit_options) {
  options.validate();
  std::vector<std::size_t> window;
  double start = 0;
  bool any = false;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    if (!frames[i].success) continue;
    if (!any) start = frames[i].timestamp;
    any = true;
    if (frames[i].timestamp < start + options.search_seconds) window.push_back(i);
  }
  if (!any) throw Error("no successfully tracked frame to take the user's neutral face from");
  auto pick = [&](const std::vector<std::size_t>& pool, bool limit_rotation) {
    return pick_neutral_frame(frames, pool, limit_rotation, model, options, fit_options);
  };
  NeutralFrameChoice choice = pick(window, true);
  if (choice.candidates > 0) {
    char seconds[32];
    std::snprintf(seconds, sizeof seconds, "%g", options.search_seconds);
    choice.reason = "best of " + std::to_string(choice.candidates) + " confident near-frontal frames in the first " +
                    seconds + " s";
    return choice;
  }
  std::vector<std::size_t> all;
  for (std::size_t i = 0; i < frames.size(); ++i)
    if (frames[i].success) all.push_back(i);
  choice = pick(all, false);
  choice.reason = "no near-frontal frame in the first seconds; best of " + std::to_string(choice.candidates) +
                  " confident frames of the whole sequence";
  return choice;
}

}  // namespace facetrack
