#include "facetrack/fit/fitter.hpp"

#include <Eigen/Dense>
#include <cmath>

#include "facetrack/core/error.hpp"
#include "response_targets.hpp"
#include "texture_term.hpp"

namespace facetrack {

void FitOptions::validate() const {
  if (windows.empty()) throw Error("fit options: at least one window size is needed");
  for (int w : windows)
    if (w < 3 || w > 61 || w % 2 == 0) throw Error("fit options: window sizes must be odd, in [3, 61]");
  if (rigid_iterations < 0 || iterations < 1) throw Error("fit options: need at least one full iteration per level");
  // A few are enough (docs/results.md); thousands are a typing mistake that looks like a hang.
  if (rigid_iterations > 100 || iterations > 100) throw Error("fit options: at most 100 iterations per level");
  if (!(prior_weight >= 0.0)) throw Error("fit options: prior_weight must be >= 0");
  if (!(clamp_sd > 0.0)) throw Error("fit options: clamp_sd must be positive");
  if (!(tolerance >= 0.0)) throw Error("fit options: tolerance must be >= 0");
  if (!(covariance_floor > 0.0)) throw Error("fit options: covariance_floor must be positive");
  if (!(kde_sigma > 0.0)) throw Error("fit options: kde_sigma must be positive");
  if (temperatures.empty()) throw Error("fit options: at least one temperature is needed");
  for (double t : temperatures)
    if (!(t > 0.0)) throw Error("fit options: temperatures must be positive");
  if (method != FitMethod::Clm && method != FitMethod::ClmAam) throw Error("fit options: unknown method");
  if (!(texture_weight >= 0.0 && texture_weight <= 1.0)) throw Error("fit options: texture_weight must be in [0, 1]");
  if (adaptive_texture_weight && !(texture_weight > 0.0))
    throw Error("fit options: the adaptive texture weight needs texture_weight (w1) > 0");
  if (texture_weight_update_iterations < 0) throw Error("fit options: texture_weight_update_iterations must be >= 0");
  if (texture_scaling != TextureScaling::HessianTrace && texture_scaling != TextureScaling::CostRatio)
    throw Error("fit options: unknown texture scaling");
  if (!(texture_scale_factor > 0.0 && std::isfinite(texture_scale_factor)))
    throw Error("fit options: texture_scale_factor must be positive");
  if (texture_levels < 0) throw Error("fit options: texture_levels must be >= 0");
  if (texture_modes < 0) throw Error("fit options: texture_modes must be >= 0");
  if (!(texture_blur >= 0.0 && texture_blur <= 10.0)) throw Error("fit options: texture_blur must be in [0, 10]");
  if (texture_descent != TextureDescent::Auto && texture_descent != TextureDescent::ProjectOut &&
      texture_descent != TextureDescent::Learned)
    throw Error("fit options: unknown texture descent");
}

const char* to_string(FitStatus status) {
  switch (status) {
    case FitStatus::Converged:
      return "converged";
    case FitStatus::MaxIterations:
      return "max_iterations";
    case FitStatus::BadStart:
      return "bad_start";
    case FitStatus::Diverged:
      return "diverged";
  }
  return "unknown";
}

const char* to_string(FitMethod method) {
  switch (method) {
    case FitMethod::Clm:
      return "clm";
    case FitMethod::ClmAam:
      return "clm+aam";
  }
  return "unknown";
}

Fitter::Fitter(const ShapeModel& shape_model, const PatchExperts& patch_experts, FitOptions options)
    : Fitter(shape_model, patch_experts, nullptr, std::move(options)) {}

Fitter::Fitter(const ShapeModel& shape_model, const PatchExperts& patch_experts, const TextureModel* texture_model,
               FitOptions options)
    : Fitter(shape_model, patch_experts, texture_model, nullptr, std::move(options)) {}

Fitter::Fitter(const ShapeModel& shape_model, const PatchExperts& patch_experts, const TextureModel* texture_model,
               const TextureRegressor* texture_regressor, FitOptions options)
    : shape_model_(shape_model), patch_experts_(patch_experts), options_(std::move(options)) {
  options_.validate();
  if (shape_model_.empty() || patch_experts_.empty())
    throw Error("fitter: the model has no shape model or patch experts");
  if (patch_experts_.num_landmarks() != shape_model_.num_points())
    throw Error("fitter: patch experts and shape model have different numbers of landmarks");
  if (options_.method == FitMethod::ClmAam) {
    const bool has_regressor = texture_regressor && !texture_regressor->empty();
    const bool learned = options_.texture_descent == TextureDescent::Learned ||
                         (options_.texture_descent == TextureDescent::Auto && has_regressor);
    descent_ = learned ? TextureDescent::Learned : TextureDescent::ProjectOut;
    if (learned) {
      if (!has_regressor)
        throw Error(
            "fitter: the learned texture descent needs a texture regressor (this model has none: retrain it with "
            "ft-train, or use the project-out descent)");
      if (texture_regressor->num_points() != shape_model_.num_points())
        throw Error("fitter: texture regressor and shape model have different numbers of landmarks");
      texture_term_ = std::make_shared<const detail::TextureTerm>(texture_regressor->texture(), 0, texture_regressor,
                                                                  shape_model_.mean_shape());
    } else {
      if (!texture_model || texture_model->empty())
        throw Error("fitter: the clm+aam method needs a texture model (this model has none)");
      if (texture_model->warp().reference().rows() != shape_model_.num_points())
        throw Error("fitter: texture model and shape model have different numbers of landmarks");
      texture_term_ = std::make_shared<const detail::TextureTerm>(*texture_model, options_.texture_modes);
    }
  }
}

namespace {

// Poses beyond these are not faces in any image: the fit refuses them (FitStatus::BadStart,
// Diverged) rather than sample at infinite coordinates.
constexpr double kMinPoseScale = 1e-6;
constexpr double kMaxFrameCoordinate = 1e5;  // reference-frame pixels

// The pull of every landmark for one Gauss-Newton step: a target position and a 2x2 weight
// (inverse covariance) per landmark, in reference-frame pixels.
struct LandmarkTargets {
  std::vector<Eigen::Vector2d> target;
  std::vector<Eigen::Matrix2d> weight;
  std::vector<double> probability;  // calibrated probability at the current estimate
};

// The fit's state within one level: the model-to-frame similarity Q and the parameters p.
struct LevelState {
  SimilarityTransform pose;  // model -> reference frame
  Eigen::VectorXd params;
};

// d x_i / d (a, b, tx, ty, p) for x_i = Q(m_i + B_i p), stacked for all landmarks (2N x 4+n).
Eigen::MatrixXd jacobian(const ShapeModel& model, const LevelState& state, const Eigen::VectorXd& local) {
  const Eigen::Index n = model.num_points();
  const Eigen::Index modes = model.num_modes();
  Eigen::MatrixXd j(2 * n, 4 + modes);
  const double a = state.pose.a, b = state.pose.b;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double x = local(2 * i), y = local(2 * i + 1);
    j.row(2 * i).head<4>() << x, -y, 1.0, 0.0;
    j.row(2 * i + 1).head<4>() << y, x, 0.0, 1.0;
    j.row(2 * i).tail(modes) = a * model.basis().row(2 * i) - b * model.basis().row(2 * i + 1);
    j.row(2 * i + 1).tail(modes) = b * model.basis().row(2 * i) + a * model.basis().row(2 * i + 1);
  }
  return j;
}

}  // namespace

FitResult Fitter::fit(const cv::Mat& image, const ShapeParameters& initial) const {
  if (image.empty() || image.type() != CV_8U) throw Error("fitter: the image must be 8-bit grey");
  const ShapeModel& model = shape_model_;
  const Eigen::Index n = model.num_points();
  const Eigen::Index modes = model.num_modes();
  const Eigen::VectorXd inverse_eigenvalues = model.eigenvalues().cwiseInverse();

  FitResult result;
  result.params.params =
      initial.params.size() == modes ? model.clamp(initial.params, options_.clamp_sd) : Eigen::VectorXd::Zero(modes);
  result.params.pose = initial.pose;
  // The fit warps the image by the pose's inverse, so a scale of (nearly) zero or a non-finite
  // pose would put the patch lookups at infinite coordinates.
  const auto usable = [](const SimilarityTransform& pose) {
    return std::isfinite(pose.a) && std::isfinite(pose.b) && std::isfinite(pose.tx) && std::isfinite(pose.ty) &&
           pose.scale() > kMinPoseScale && pose.scale() < 1.0 / kMinPoseScale;
  };
  const auto stop = [&](FitStatus status, const char* reason) {
    result.shape = model.instance(result.params.params, result.params.pose);
    result.status = status;
    result.reason = reason;
    result.confidence = 0.0;
    return result;
  };
  if (!usable(initial.pose) || !result.params.params.allFinite())
    return stop(FitStatus::BadStart, "the start pose is not finite or its scale is not positive");

  const int levels = static_cast<int>(options_.windows.size());
  const int first_scale = std::max(0, patch_experts_.num_scales() - levels);
  bool converged = false;
  LandmarkTargets targets;
  targets.target.resize(n);
  targets.weight.resize(n);
  targets.probability.resize(n);
  std::vector<ResponseMap> maps(n);

  // The texture term (ClmAam): the finest `texture_levels` levels use it. K and Q_0 (eq. 18)
  // are fixed at the first texture step, the initial estimate; w follows eq. 18 if adaptive.
  const bool use_texture = options_.method == FitMethod::ClmAam && texture_term_;
  const int texture_levels = options_.texture_levels <= 0 ? levels : std::min(levels, options_.texture_levels);
  const double adaptive_a = options_.adaptive_texture_weight ? -std::log(options_.texture_weight) : 0.0;
  double texture_scale = 0.0;         // K
  double initial_texture_cost = 0.0;  // Q_0
  double texture_weight = options_.texture_weight;
  int texture_steps = 0;

  for (int level = 0; level < levels; ++level) {
    const int s = std::min(first_scale + level, patch_experts_.num_scales() - 1);
    const int window = options_.windows[static_cast<std::size_t>(level)];
    const ReferenceFrame& frame = patch_experts_.scale(s).frame;
    // The image is warped once per level; within it the fit moves in the frame.
    const SimilarityTransform image_to_frame = frame.image_to_frame(result.params.pose);
    if (!usable(image_to_frame)) return stop(FitStatus::Diverged, "the pose ran off to a degenerate scale");
    const cv::Mat warped = frame.warp(image, image_to_frame);
    const std::vector<cv::Mat> channels = patch_channels(warped, patch_experts_.num_channels());
    LevelState state{image_to_frame * result.params.pose, result.params.params};
    // The texture is sampled from the same warped image as the patches, so that the shape, the
    // Jacobians and the image derivatives are all in this level's frame pixels.
    const bool level_texture = use_texture && level >= levels - texture_levels;
    const detail::TextureImage texture_image =
        level_texture ? detail::make_texture_image(warped, options_.texture_blur) : detail::TextureImage{};

    const double temperature = options_.temperatures[std::min<std::size_t>(level, options_.temperatures.size() - 1)];
    const ResponseApproximation approximation =
        level + 1 == levels ? options_.final_approximation : options_.approximation;
    converged = false;
    const int steps = options_.rigid_iterations + options_.iterations;
    for (int step = 0; step < steps; ++step) {
      const bool rigid = step < options_.rigid_iterations;
      const Eigen::VectorXd local = model.mean() + model.basis() * state.params;
      const Shape2D current = state.pose.apply(as_shape(local));
      if (!(current.cwiseAbs().maxCoeff() < kMaxFrameCoordinate)) {
        result.params.pose = image_to_frame.inverse() * state.pose;
        result.params.params = state.params;
        return stop(FitStatus::Diverged, "the landmarks ran off the reference frame");
      }

#pragma omp parallel for if (options_.parallel) schedule(static)
      for (Eigen::Index i = 0; i < n; ++i) {
        const Eigen::Vector2d x = current.row(i).transpose();
        maps[i] = patch_experts_.response(channels, s, static_cast<int>(i), x, window, temperature);
        targets.probability[i] = detail::probability_at(maps[i], x);
        if (approximation == ResponseApproximation::Gaussian) {
          const detail::GaussianTarget g = detail::gaussian_target(maps[i], options_.subpixel_peak);
          targets.target[i] = g.mean;
          targets.weight[i] = (g.covariance + options_.covariance_floor * Eigen::Matrix2d::Identity()).inverse();
        } else {
          targets.target[i] = detail::mean_shift_target(maps[i], x, options_.kde_sigma);
          targets.weight[i] = Eigen::Matrix2d::Identity() / (options_.kde_sigma * options_.kde_sigma);
        }
      }

      // Gauss-Newton on 1/2 |p|^2_{Lambda^-1} + 1/2 sum |x_i - u_i|^2_{W_i}  (eqs. 12, 17).
      const Eigen::MatrixXd j = jacobian(model, state, local);
      const Eigen::Index unknowns = rigid ? 4 : 4 + modes;
      Eigen::MatrixXd h = Eigen::MatrixXd::Zero(unknowns, unknowns);
      Eigen::VectorXd g = Eigen::VectorXd::Zero(unknowns);
      double cost = 0.0;
      for (Eigen::Index i = 0; i < n; ++i) {
        const auto ji = j.block(2 * i, 0, 2, unknowns);
        const Eigen::Vector2d r = targets.target[i] - current.row(i).transpose();
        const Eigen::Matrix<double, Eigen::Dynamic, 2> jt_w = ji.transpose() * targets.weight[i];
        h.noalias() += jt_w * ji;
        g.noalias() += jt_w * r;
        cost += 0.5 * r.dot(targets.weight[i] * r);
      }
      if (level_texture) {
        // The texture's full-size terms are needed once, at the initial estimate, for K.
        const bool first = texture_steps == 0;
        const Eigen::Index texture_unknowns = first ? 4 + modes : unknowns;
        const detail::TextureLinearisation texture =
            descent_ == TextureDescent::Learned
                ? texture_term_->linearise_learned(texture_image, current, j, texture_unknowns)
                : texture_term_->linearise(texture_image, current, j, texture_unknowns);
        if (texture.valid) {
          if (first) {
            double landmark_trace = 0.0;
            for (Eigen::Index i = 0; i < n; ++i) {
              const auto ji = j.block(2 * i, 0, 2, 4 + modes);
              landmark_trace += (ji.transpose() * targets.weight[i] * ji).trace();
            }
            const double k = options_.texture_scaling == TextureScaling::HessianTrace
                                 ? landmark_trace / texture.hessian.trace()
                                 : cost / texture.cost;
            texture_scale = std::isfinite(k) && k > 0.0 ? options_.texture_scale_factor * k : 0.0;
            initial_texture_cost = texture.cost;
          }
          const bool update = options_.texture_weight_update_iterations == 0 ||
                              texture_steps < options_.texture_weight_update_iterations;
          if (options_.adaptive_texture_weight && update && initial_texture_cost > 0.0) {
            const double ratio = texture.cost / initial_texture_cost;
            texture_weight = std::exp(-adaptive_a * ratio * ratio);
          }
          ++texture_steps;
          // Eqs. 11 and 15; g is the negative gradient here, hence the minus on SD^T r.
          const double wk = texture_weight * texture_scale;
          h *= 1.0 - texture_weight;
          g *= 1.0 - texture_weight;
          h.noalias() += wk * texture.hessian.topLeftCorner(unknowns, unknowns);
          g.noalias() -= wk * texture.gradient.head(unknowns);
          result.texture_cost = texture.cost;
          result.texture_weight = texture_weight;
          result.texture_scale = texture_scale;
        }
      }
      cost += 0.5 * options_.prior_weight * state.params.dot(inverse_eigenvalues.cwiseProduct(state.params));
      if (!rigid) {
        h.bottomRightCorner(modes, modes).diagonal() += options_.prior_weight * inverse_eigenvalues;
        g.tail(modes) -= options_.prior_weight * inverse_eigenvalues.cwiseProduct(state.params);
      }
      result.cost = cost;
      const Eigen::VectorXd delta = h.ldlt().solve(g);
      if (!delta.allFinite()) break;  // degenerate system (e.g. a flat image): keep the estimate

      state.pose.a += delta(0);
      state.pose.b += delta(1);
      state.pose.tx += delta(2);
      state.pose.ty += delta(3);
      if (!rigid) state.params = model.clamp(state.params + delta.tail(modes), options_.clamp_sd);
      ++result.iterations;

      const Shape2D moved = state.pose.apply(as_shape(model.mean() + model.basis() * state.params));
      const double movement = (moved - current).rowwise().norm().maxCoeff();
      if (!rigid && movement < options_.tolerance) {
        converged = true;
        break;
      }
    }
    result.params.pose = image_to_frame.inverse() * state.pose;
    result.params.params = state.params;
  }

  result.shape = model.instance(result.params.params, result.params.pose);
  double total = 0.0;
  for (double p : targets.probability) total += p;
  result.confidence = n > 0 ? total / static_cast<double>(n) : 0.0;
  result.status = converged ? FitStatus::Converged : FitStatus::MaxIterations;
  result.reason = converged ? "the landmarks moved less than the tolerance at the finest level"
                            : "all iterations of the finest level were used";
  return result;
}

}  // namespace facetrack
