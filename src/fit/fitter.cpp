#include "facetrack/fit/fitter.hpp"

#include <Eigen/Dense>
#include <cmath>

#include "facetrack/core/check.hpp"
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
  if (shape_modes < 0) throw Error("fit options: shape_modes must be >= 0 (0: all)");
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

const char* to_string(ResponseApproximation approximation) {
  return enum_word(approximation);
}

const char* to_string(FitMethod method) {
  return enum_word(method);
}

const char* to_string(TextureScaling scaling) {
  return enum_word(scaling);
}

const char* to_string(TextureDescent descent) {
  return enum_word(descent);
}

const char* to_string(FitStatus status) {
  return enum_word(status);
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

Fitter Fitter::with_texture_template(const Eigen::VectorXf& mean) const {
  FACETRACK_CHECK(texture_term_ && descent_ == TextureDescent::ProjectOut);
  if (mean.size() != texture_term_->num_pixels() || !mean.allFinite())
    throw Error("fitter: a texture template needs one finite value per texture pixel");
  Fitter copy = *this;
  copy.texture_term_ = std::make_shared<const detail::TextureTerm>(texture_term_->with_mean(mean.cast<double>()));
  return copy;
}

namespace {

// Poses beyond these are not faces in any image: the fit refuses them (FitStatus::BadStart,
// Diverged) rather than sample at infinite coordinates.
constexpr double kMinPoseScale = 1e-6;
constexpr double kMaxFrameCoordinate = 1e5;  // reference-frame pixels

// The fit warps the image by the pose's inverse, so a scale of (nearly) zero or a non-finite
// pose would put the patch lookups at infinite coordinates.
bool usable_pose(const SimilarityTransform& pose) {
  return std::isfinite(pose.a) && std::isfinite(pose.b) && std::isfinite(pose.tx) && std::isfinite(pose.ty) &&
         pose.scale() > kMinPoseScale && pose.scale() < 1.0 / kMinPoseScale;
}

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

// One level's image: warped once into its patch scale's reference frame, with the patch
// experts' channels and (for a texture level) the texture's image, all in that frame's pixels.
struct LevelImage {
  int scale = 0;
  int window = 0;
  double temperature = 1.0;
  ResponseApproximation approximation = ResponseApproximation::Gaussian;
  SimilarityTransform image_to_frame;
  std::vector<cv::Mat> channels;
  bool uses_texture = false;
  detail::TextureImage texture_image;
};

// The normal equations of one Gauss-Newton step, h delta = g (g the negative gradient), and the
// objective at the current estimate.
struct NormalEquations {
  Eigen::MatrixXd h;
  Eigen::VectorXd g;
  double cost = 0.0;
};

// How a level ended.
enum class LevelEnd { Converged, MaxIterations, NonFiniteStep, Diverged };

// d x_i / d (a, b, tx, ty, p_1..p_modes) for x_i = Q(m_i + B_i p), stacked for all landmarks
// (2N x 4+modes): the pose and the first `modes` shape parameters, those the fit moves.
Eigen::MatrixXd jacobian(const ShapeModel& model, const LevelState& state, const Eigen::VectorXd& local,
                         Eigen::Index modes) {
  const Eigen::Index n = model.num_points();
  const auto basis = model.basis().leftCols(modes);
  Eigen::MatrixXd j(2 * n, 4 + modes);
  const double a = state.pose.a, b = state.pose.b;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double x = local(2 * i), y = local(2 * i + 1);
    j.row(2 * i).head<4>() << x, -y, 1.0, 0.0;
    j.row(2 * i + 1).head<4>() << y, x, 0.0, 1.0;
    j.row(2 * i).tail(modes) = a * basis.row(2 * i) - b * basis.row(2 * i + 1);
    j.row(2 * i + 1).tail(modes) = b * basis.row(2 * i) + a * basis.row(2 * i + 1);
  }
  return j;
}

// The patch experts' term of eqs. 12 and 17, 1/2 sum |x_i - u_i|^2_{W_i}, linearised for the
// first `unknowns` parameters: H = J^T W J and g = J^T W r with W block diagonal (the targets'
// 2 x 2 weights), as one product over all landmarks rather than one small product each (whose
// setup cost more than its multiply-adds).
NormalEquations landmark_equations(const Eigen::MatrixXd& j, const Shape2D& current, const LandmarkTargets& targets,
                                   Eigen::Index unknowns) {
  NormalEquations equations{Eigen::MatrixXd(unknowns, unknowns), Eigen::VectorXd(unknowns), 0.0};
  const auto ju = j.leftCols(unknowns);
  Eigen::MatrixXd weighted(j.rows(), unknowns);  // W J
  Eigen::VectorXd weighted_residual(j.rows());   // W r
  for (Eigen::Index i = 0; i < current.rows(); ++i) {
    const Eigen::Vector2d r = targets.target[i] - current.row(i).transpose();
    weighted.middleRows<2>(2 * i).noalias() = targets.weight[i] * ju.middleRows<2>(2 * i);
    weighted_residual.segment<2>(2 * i).noalias() = targets.weight[i] * r;
    equations.cost += 0.5 * r.dot(weighted_residual.segment<2>(2 * i));
  }
  Eigen::MatrixXd lower(unknowns, unknowns);
  lower.triangularView<Eigen::Lower>() = ju.transpose() * weighted;  // symmetric: half the products
  equations.h = lower.selfadjointView<Eigen::Lower>();
  equations.g.noalias() = ju.transpose() * weighted_residual;
  return equations;
}

// trace(H_c) over all parameters (pose and shape), for K = trace(H_c) / trace(H_a): per landmark
// trace(J_i^T W_i J_i) = w00 |row x|^2 + (w01 + w10) (row x . row y) + w11 |row y|^2.
double landmark_hessian_trace(const Eigen::MatrixXd& j, const LandmarkTargets& targets) {
  double trace = 0.0;
  for (std::size_t i = 0; i < targets.weight.size(); ++i) {
    const Eigen::Index row = 2 * static_cast<Eigen::Index>(i);
    const Eigen::Matrix2d& w = targets.weight[i];
    trace += w(0, 0) * j.row(row).squaredNorm() + (w(0, 1) + w(1, 0)) * j.row(row).dot(j.row(row + 1)) +
             w(1, 1) * j.row(row + 1).squaredNorm();
  }
  return trace;
}

// The fit's texture state (ClmAam): K and Q_0 (eq. 18) are fixed at the first texture step, the
// initial estimate; w follows eq. 18 when adaptive.
struct TextureState {
  double scale = 0.0;         // K
  double initial_cost = 0.0;  // Q_0
  double weight = 0.0;        // w
  int steps = 0;
};

// One call of Fitter::fit: the models, the options and the state of the fit, with each stage of
// the fit a method.
class FitRun {
 public:
  FitRun(const ShapeModel& model, const PatchExperts& experts, const FitOptions& options,
         const detail::TextureTerm* texture_term, TextureDescent descent)
      : model_(model),
        experts_(experts),
        options_(options),
        texture_term_(options.method == FitMethod::ClmAam ? texture_term : nullptr),
        descent_(descent),
        inverse_eigenvalues_(model.eigenvalues().cwiseInverse()),
        moving_modes_(options.shape_modes > 0 ? std::min<Eigen::Index>(options.shape_modes, model.num_modes())
                                              : model.num_modes()),
        levels_(static_cast<int>(options.windows.size())) {
    const std::size_t n = static_cast<std::size_t>(model.num_points());
    targets_.target.resize(n);
    targets_.weight.resize(n);
    targets_.probability.resize(n);
    maps_.resize(n);
    texture_.weight = options.texture_weight;
  }

  FitResult run(const cv::Mat& image, const ShapeParameters& initial) {
    const Eigen::Index modes = model_.num_modes();
    result_.params.params =
        initial.params.size() == modes ? model_.clamp(initial.params, options_.clamp_sd) : Eigen::VectorXd::Zero(modes);
    result_.params.pose = initial.pose;
    if (!usable_pose(initial.pose) || !result_.params.params.allFinite())
      return stop(FitStatus::BadStart, "the start pose is not finite or its scale is not positive");
    LevelEnd end = LevelEnd::MaxIterations;
    LevelImage level_image;
    for (int level = 0; level < levels_; ++level) {
      level_image = prepare_level(image, level);
      if (!usable_pose(level_image.image_to_frame))
        return stop(FitStatus::Diverged, "the pose ran off to a degenerate scale");
      end = fit_level(level_image);
      if (end == LevelEnd::Diverged) return stop(FitStatus::Diverged, "the landmarks ran off the reference frame");
    }
    return finish(end, level_image);
  }

 private:
  // The patch scale, window, temperature and approximation of `level`, and the image warped into
  // its frame at the current pose. Within the level the fit moves in the frame.
  LevelImage prepare_level(const cv::Mat& image, int level) const {
    LevelImage li;
    const int first_scale = std::max(0, experts_.num_scales() - levels_);
    li.scale = std::min(first_scale + level, experts_.num_scales() - 1);
    li.window = options_.windows[static_cast<std::size_t>(level)];
    li.temperature = options_.temperatures[std::min<std::size_t>(level, options_.temperatures.size() - 1)];
    li.approximation = level + 1 == levels_ ? options_.final_approximation : options_.approximation;
    const ReferenceFrame& frame = experts_.scale(li.scale).frame;
    li.image_to_frame = frame.image_to_frame(result_.params.pose);
    if (!usable_pose(li.image_to_frame)) return li;
    const cv::Mat warped = frame.warp(image, li.image_to_frame);
    li.channels = patch_channels(warped, experts_.num_channels());
    // The finest `texture_levels` levels use the texture, sampled from the same warped image as
    // the patches, so that the shape, the Jacobians and the image derivatives are all in this
    // level's frame pixels.
    const int texture_levels = options_.texture_levels <= 0 ? levels_ : std::min(levels_, options_.texture_levels);
    li.uses_texture = texture_term_ != nullptr && level >= levels_ - texture_levels;
    if (li.uses_texture) li.texture_image = detail::make_texture_image(warped, options_.texture_blur);
    return li;
  }

  // The rigid steps, then the full steps of one level. The estimate (in image coordinates) is
  // in result_.params afterwards.
  LevelEnd fit_level(const LevelImage& li) {
    LevelState state{li.image_to_frame * result_.params.pose, result_.params.params};
    LevelEnd end = LevelEnd::MaxIterations;
    const int steps = options_.rigid_iterations + options_.iterations;
    for (int step = 0; step < steps && end == LevelEnd::MaxIterations; ++step)
      end = gauss_newton_step(li, state, step < options_.rigid_iterations);
    result_.params.pose = li.image_to_frame.inverse() * state.pose;
    result_.params.params = state.params;
    return end;
  }

  // One regularised Gauss-Newton step (eqs. 12 and 17; with the texture, eqs. 11 and 15), pose
  // only when `rigid`. MaxIterations: the level goes on.
  LevelEnd gauss_newton_step(const LevelImage& li, LevelState& state, bool rigid) {
    const Eigen::Index modes = moving_modes_;
    const Eigen::VectorXd local = model_.mean() + model_.basis() * state.params;
    const Shape2D current = state.pose.apply(as_shape(local));
    if (!(current.cwiseAbs().maxCoeff() < kMaxFrameCoordinate)) return LevelEnd::Diverged;

    compute_targets(li, current);
    const Eigen::MatrixXd j = jacobian(model_, state, local, modes);
    const Eigen::Index unknowns = rigid ? 4 : 4 + modes;
    NormalEquations equations = landmark_equations(j, current, targets_, unknowns);
    if (li.uses_texture) add_texture_term(li, current, j, unknowns, equations);
    add_shape_prior(state.params, rigid, equations);
    result_.cost = equations.cost;
    const Eigen::VectorXd delta = equations.h.ldlt().solve(equations.g);
    // A degenerate system (e.g. a flat image): the estimate before the step is kept.
    if (!delta.allFinite()) return LevelEnd::NonFiniteStep;

    state.pose.a += delta(0);
    state.pose.b += delta(1);
    state.pose.tx += delta(2);
    state.pose.ty += delta(3);
    if (!rigid) {
      state.params.head(modes) += delta.tail(modes);
      state.params = model_.clamp(state.params, options_.clamp_sd);
    }
    ++result_.iterations;

    const Shape2D moved = state.pose.apply(as_shape(model_.mean() + model_.basis() * state.params));
    const double movement = (moved - current).rowwise().norm().maxCoeff();
    return !rigid && movement < options_.tolerance ? LevelEnd::Converged : LevelEnd::MaxIterations;
  }

  // Every landmark's response map around `current` and the target and weight it gives (eq. 5,
  // or the mean-shift target).
  void compute_targets(const LevelImage& li, const Shape2D& current) {
    const Eigen::Index n = current.rows();
#pragma omp parallel for if (options_.parallel) schedule(static)
    for (Eigen::Index i = 0; i < n; ++i) {
      const Eigen::Vector2d x = current.row(i).transpose();
      maps_[i] = experts_.response(li.channels, li.scale, static_cast<int>(i), x, li.window, li.temperature);
      targets_.probability[i] = detail::probability_at(maps_[i], x);
      if (li.approximation == ResponseApproximation::Gaussian) {
        const detail::GaussianTarget g = detail::gaussian_target(maps_[i], options_.subpixel_peak);
        targets_.target[i] = g.mean;
        targets_.weight[i] = (g.covariance + options_.covariance_floor * Eigen::Matrix2d::Identity()).inverse();
      } else {
        targets_.target[i] = detail::mean_shift_target(maps_[i], x, options_.kde_sigma);
        targets_.weight[i] = Eigen::Matrix2d::Identity() / (options_.kde_sigma * options_.kde_sigma);
      }
    }
  }

  // The texture term (eqs. 11 and 15): h = (1 - w) h + w K H_a, g = (1 - w) g - w K SD^T r (g is
  // the negative gradient). The first texture step, at the initial estimate, fixes K and Q_0.
  void add_texture_term(const LevelImage& li, const Shape2D& current, const Eigen::MatrixXd& j, Eigen::Index unknowns,
                        NormalEquations& equations) {
    // K is fixed at the first texture step, the initial estimate, from whole traces.
    const bool first = texture_.steps == 0;
    const detail::TextureLinearisation texture =
        descent_ == TextureDescent::Learned ? texture_term_->linearise_learned(li.texture_image, current, j, unknowns)
                                            : texture_term_->linearise(li.texture_image, current, j, unknowns);
    if (!texture.valid) return;
    if (first) choose_texture_scale(texture, landmark_hessian_trace(j, targets_), equations.cost);
    const bool update =
        options_.texture_weight_update_iterations == 0 || texture_.steps < options_.texture_weight_update_iterations;
    if (options_.adaptive_texture_weight && update && texture_.initial_cost > 0.0) {
      const double a = -std::log(options_.texture_weight);  // eq. 19
      const double ratio = texture.cost / texture_.initial_cost;
      texture_.weight = std::exp(-a * ratio * ratio);
    }
    ++texture_.steps;
    const double w = texture_.weight;
    const double wk = w * texture_.scale;
    equations.h *= 1.0 - w;
    equations.g *= 1.0 - w;
    equations.h.noalias() += wk * texture.hessian.topLeftCorner(unknowns, unknowns);
    equations.g.noalias() -= wk * texture.gradient.head(unknowns);
    result_.texture_cost = texture.cost;
    result_.texture_weight = w;
    result_.texture_scale = texture_.scale;
  }

  // K of eq. 8 (TextureScaling) and Q_0 of eq. 18, from the first texture step.
  void choose_texture_scale(const detail::TextureLinearisation& texture, double landmark_trace, double landmark_cost) {
    const double k = options_.texture_scaling == TextureScaling::HessianTrace ? landmark_trace / texture.full_trace
                                                                              : landmark_cost / texture.cost;
    texture_.scale = std::isfinite(k) && k > 0.0 ? options_.texture_scale_factor * k : 0.0;
    texture_.initial_cost = texture.cost;
  }

  // The shape prior 1/2 |p|^2_{Lambda^-1}, weighted (in the cost always, over every mode; in the
  // step, for the modes the fit moves, when the shape moves).
  void add_shape_prior(const Eigen::VectorXd& params, bool rigid, NormalEquations& equations) const {
    const Eigen::Index modes = moving_modes_;
    equations.cost += 0.5 * options_.prior_weight * params.dot(inverse_eigenvalues_.cwiseProduct(params));
    if (rigid) return;
    const auto inverse = inverse_eigenvalues_.head(modes);
    equations.h.bottomRightCorner(modes, modes).diagonal() += options_.prior_weight * inverse;
    equations.g.tail(modes) -= options_.prior_weight * inverse.cwiseProduct(params.head(modes));
  }

  // The mean calibrated probability at the returned landmarks, with the finest level's experts:
  // a one-pixel response map at each (the map's probability is per pixel, whatever its window).
  double confidence_at_result(const LevelImage& li) const {
    const Eigen::Index n = model_.num_points();
    if (n == 0) return 0.0;
    const SimilarityTransform model_to_frame = li.image_to_frame * result_.params.pose;
    const Shape2D landmarks = model_to_frame.apply(as_shape(model_.mean() + model_.basis() * result_.params.params));
    double total = 0.0;
    for (Eigen::Index i = 0; i < n; ++i) {
      const Eigen::Vector2d x = landmarks.row(i).transpose();
      total += detail::probability_at(
          experts_.response(li.channels, li.scale, static_cast<int>(i), x, 1, li.temperature), x);
    }
    return total / static_cast<double>(n);
  }

  FitResult finish(LevelEnd end, const LevelImage& finest) {
    result_.shape = model_.instance(result_.params.params, result_.params.pose);
    result_.confidence = confidence_at_result(finest);
    switch (end) {
      case LevelEnd::Converged:
        result_.status = FitStatus::Converged;
        result_.reason = "the landmarks moved less than the tolerance at the finest level";
        break;
      case LevelEnd::NonFiniteStep:
        result_.status = FitStatus::NonFiniteStep;
        result_.reason =
            "the finest level's Gauss-Newton step was not finite (a degenerate system, e.g. a flat image); the "
            "estimate before it is returned";
        break;
      default:
        result_.status = FitStatus::MaxIterations;
        result_.reason = "all iterations of the finest level were used";
    }
    return result_;
  }

  // No fit (BadStart, Diverged): the shape where the estimate is, confidence 0.
  FitResult stop(FitStatus status, const char* reason) {
    result_.shape = model_.instance(result_.params.params, result_.params.pose);
    result_.status = status;
    result_.reason = reason;
    result_.confidence = 0.0;
    return result_;
  }

  const ShapeModel& model_;
  const PatchExperts& experts_;
  const FitOptions& options_;
  const detail::TextureTerm* texture_term_;  // null for Clm
  const TextureDescent descent_;
  const Eigen::VectorXd inverse_eigenvalues_;
  const Eigen::Index moving_modes_;  // FitOptions::shape_modes, at most the model's
  const int levels_;
  LandmarkTargets targets_;
  std::vector<ResponseMap> maps_;
  TextureState texture_;
  FitResult result_;
};

}  // namespace

FitResult Fitter::fit(const cv::Mat& image, const ShapeParameters& initial) const {
  if (image.empty() || image.type() != CV_8U) throw Error("fitter: the image must be 8-bit grey");
  return FitRun(shape_model_, patch_experts_, options_, texture_term_.get(), descent_).run(image, initial);
}

}  // namespace facetrack
