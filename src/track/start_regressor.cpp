#include "facetrack/track/start_regressor.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/objdetect.hpp>
#include <random>

#include "facetrack/core/check.hpp"
#include "facetrack/core/error.hpp"
#include "facetrack/core/evaluation.hpp"
#include "facetrack/core/landmarks.hpp"
#include "facetrack/core/model_file.hpp"
#include "facetrack/patches/reference_frame.hpp"

namespace facetrack {

namespace {
constexpr int kPoseOutputs = 4;  // a - 1, b, tx, ty of the correction similarity
constexpr double kPi = 3.14159265358979323846;

// The regression works in crop coordinates centred on the crop (so that a rotation correction
// does not also move the face across the crop); this adds the centre back for the warp.
SimilarityTransform centred_to_pixels(int crop_size) {
  const double c = 0.5 * (crop_size - 1);
  return {1.0, 0.0, c, c};
}

// HOG with 8 px cells, 16 px blocks and an 8 px stride: the usual layout, coarse enough that a
// face a few pixels off still gives a similar descriptor, fine enough to see where the eyes are.
cv::HOGDescriptor make_hog(int crop_size) {
  return cv::HOGDescriptor(cv::Size(crop_size, crop_size), cv::Size(16, 16), cv::Size(8, 8), cv::Size(8, 8), 9);
}
// Local stages: one 16 x 16 block (2 x 2 cells of 8 px) per landmark.
constexpr int kLocalBlock = 16;
cv::HOGDescriptor make_local_hog() {
  return cv::HOGDescriptor(cv::Size(kLocalBlock, kLocalBlock), cv::Size(16, 16), cv::Size(8, 8), cv::Size(8, 8), 9);
}

// A stage's crop frame: model -> crop pixels.
SimilarityTransform model_to_pixels(const StartRegressorStage& stage) {
  return centred_to_pixels(stage.crop_size) * stage.model_to_crop;
}

// The stage's output applied to a start: the correction R (in centred crop coordinates) moves
// the pose to pose * M^-1 * R * M, and the predicted parameters replace the first ones.
ShapeParameters apply_stage_output(const Eigen::VectorXf& y, const ShapeParameters& start,
                                   const SimilarityTransform& model_to_crop, int shape_modes,
                                   const ShapeModel& shape_model) {
  FACETRACK_CHECK(y.size() == kPoseOutputs + shape_modes);
  const SimilarityTransform correction{1.0 + y(0), y(1), y(2), y(3)};
  ShapeParameters out;
  out.pose = start.pose * model_to_crop.inverse() * correction * model_to_crop;
  out.params = Eigen::VectorXd::Zero(shape_model.num_modes());
  for (int i = 0; i < shape_modes && i < shape_model.num_modes(); ++i) out.params(i) = y(kPoseOutputs + i);
  out.params = shape_model.clamp(out.params);
  return out;
}

// What a stage should predict for `start`: the correction that takes the mean at the start's
// pose onto the truth's pose, and the truth's first parameters.
Eigen::VectorXf stage_target(const ShapeParameters& start, const Shape2D& truth,
                             const SimilarityTransform& model_to_crop, int shape_modes, const ShapeModel& shape_model) {
  const SimilarityTransform image_to_crop = model_to_crop * start.pose.inverse();
  const ShapeParameters truth_in_crop = shape_model.project(image_to_crop.apply(truth));
  const SimilarityTransform correction = truth_in_crop.pose * model_to_crop.inverse();
  Eigen::VectorXf y(kPoseOutputs + shape_modes);
  y(0) = static_cast<float>(correction.a - 1.0);
  y(1) = static_cast<float>(correction.b);
  y(2) = static_cast<float>(correction.tx);
  y(3) = static_cast<float>(correction.ty);
  y.tail(shape_modes) = shape_model.clamp(truth_in_crop.params).head(shape_modes).cast<float>();
  return y;
}

// The sums a ridge regression needs, over some rows of X and Y: accumulated once per stage and
// combined, so that trying several ridge strengths and refitting on every row costs one pass.
struct RegressionSums {
  Eigen::MatrixXd xx, xy;
  Eigen::VectorXd x, y;
  double n = 0.0;

  RegressionSums(const Eigen::MatrixXf& X, const Eigen::MatrixXf& Y, const std::vector<int>& rows) {
    Eigen::MatrixXd Xr(rows.size(), X.cols()), Yr(rows.size(), Y.cols());
    for (int i = 0; i < static_cast<int>(rows.size()); ++i) {
      Xr.row(i) = X.row(rows[i]).cast<double>();
      Yr.row(i) = Y.row(rows[i]).cast<double>();
    }
    xx = Eigen::MatrixXd::Zero(X.cols(), X.cols());
    xx.selfadjointView<Eigen::Lower>().rankUpdate(Xr.transpose());
    xx = xx.selfadjointView<Eigen::Lower>();
    xy = Xr.transpose() * Yr;
    x = Xr.colwise().sum().transpose();
    y = Yr.colwise().sum().transpose();
    n = static_cast<double>(rows.size());
  }
  RegressionSums& operator+=(const RegressionSums& o) {
    xx += o.xx;
    xy += o.xy;
    x += o.x;
    y += o.y;
    n += o.n;
    return *this;
  }
};

// Ridge regression from the sums, with the bias in the last row of the result. The ridge is
// lambda times the mean diagonal of the centred X'X / n.
Eigen::MatrixXf fit_ridge(const RegressionSums& s, double lambda) {
  const long d = s.xx.rows();
  const Eigen::VectorXd x_mean = s.x / s.n, y_mean = s.y / s.n;
  Eigen::MatrixXd A = s.xx / s.n - x_mean * x_mean.transpose();
  const Eigen::MatrixXd b = s.xy / s.n - x_mean * y_mean.transpose();
  A.diagonal().array() += lambda * A.trace() / static_cast<double>(d);
  const Eigen::MatrixXd W = A.llt().solve(b);
  Eigen::MatrixXf out(d + 1, s.xy.cols());
  out.topRows(d) = W.cast<float>();
  out.row(d) = (y_mean - W.transpose() * x_mean).transpose().cast<float>();
  return out;
}

Eigen::VectorXf predict(const Eigen::MatrixXf& stage, const Eigen::VectorXf& x) {
  const long d = stage.rows() - 1;
  return stage.topRows(d).transpose() * x + stage.row(d).transpose();
}
// The stages, untrained: each one's crop holds the mean shape's bounding box centred, its larger
// side a fraction of the crop.
std::vector<StartRegressorStage> untrained_stages(const ShapeModel& shape_model, const StartRegressorOptions& options) {
  const Shape2D mean = shape_model.mean_shape();
  const Eigen::RowVector2d lo = mean.colwise().minCoeff(), hi = mean.colwise().maxCoeff();
  const Eigen::RowVector2d mid = 0.5 * (lo + hi);
  const auto make_stage = [&](StartRegressorStage::Kind kind, int crop_size, double face_fraction) {
    const double scale = face_fraction * crop_size / (hi - lo).maxCoeff();
    return StartRegressorStage{kind, crop_size, {scale, 0.0, -scale * mid.x(), -scale * mid.y()}, {}};
  };
  std::vector<StartRegressorStage> stages;
  for (int i = 0; i < options.global_stages; ++i)
    stages.push_back(make_stage(StartRegressorStage::Kind::Global, options.crop_size, options.face_fraction));
  for (int i = 0; i < options.local_stages; ++i)
    stages.push_back(
        make_stage(StartRegressorStage::Kind::Local, options.local_crop_size, options.local_face_fraction));
  return stages;
}

// A training image with its truth and its detector start.
struct TrainingView {
  cv::Mat image;
  Shape2D truth;
  ShapeParameters detector_start;
  bool held_out = false;
};

// The training images and truths, with mirrors. A tenth of the faces is held out (to choose the
// ridge), by image, so that a face's mirror and perturbed starts stay on one side.
std::vector<TrainingView> training_views(const std::vector<StartTrainingFace>& faces,
                                         const StartRegressorOptions& options, std::mt19937_64& rng) {
  std::vector<int> order(faces.size());
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), rng);
  std::vector<bool> held_out(faces.size(), false);
  for (std::size_t i = 0; i < faces.size() / 10; ++i) held_out[order[i]] = true;
  std::vector<TrainingView> views;
  for (std::size_t i = 0; i < faces.size(); ++i) {
    const StartTrainingFace& face = faces[i];
    if (face.image == nullptr || face.image->image.empty())
      throw Error("start regressor: a training face has no image loaded");
    views.push_back({face.image->image, face.image->shape, face.start, held_out[i]});
    if (options.mirroring.enabled) {
      auto [image, shape] = mirror(face.image->image, face.image->shape, options.mirroring.label_x_offset);
      ShapeParameters start = face.start;
      // The mean is symmetric (the shape model is trained with mirrors), so the mirrored start
      // is the mirrored pose: x -> width - 1 - x flips the rotation.
      start.pose = {start.pose.a, -start.pose.b, face.image->image.cols - 1 - start.pose.tx, start.pose.ty};
      start.params = Eigen::VectorXd();
      views.push_back({image, shape, start, held_out[i]});
    }
  }
  return views;
}

struct TrainingStart {
  int view;
  ShapeParameters params;
};

// Every view's starts: its detector start and perturbed copies of it.
std::vector<TrainingStart> training_starts(const std::vector<TrainingView>& views, const StartRegressorOptions& options,
                                           std::mt19937_64& rng) {
  std::vector<TrainingStart> starts;
  std::normal_distribution<double> normal(0.0, 1.0);
  for (int v = 0; v < static_cast<int>(views.size()); ++v) {
    for (int k = 0; k < options.starts_per_face; ++k) {
      ShapeParameters s = views[v].detector_start;
      if (k > 0) {
        const SimilarityTransform delta = SimilarityTransform::from_scale_rotation(
            std::exp(options.scale_sd * normal(rng)), options.rotation_sd_degrees * kPi / 180.0 * normal(rng),
            options.translation_sd * normal(rng), options.translation_sd * normal(rng));
        s.pose = s.pose * delta;
      }
      starts.push_back({v, s});
    }
  }
  return starts;
}

// The cascade's training: the views, their starts split into training and held-out rows, and
// every start's current estimate, which each trained stage moves on.
class CascadeTraining {
 public:
  CascadeTraining(std::vector<TrainingView> views, std::vector<TrainingStart> starts, const ShapeModel& shape_model,
                  int shape_modes)
      : views_(std::move(views)), starts_(std::move(starts)), shape_model_(shape_model), shape_modes_(shape_modes) {
    for (int r = 0; r < static_cast<int>(starts_.size()); ++r)
      (views_[starts_[r].view].held_out ? held_rows_ : train_rows_).push_back(r);
    for (const TrainingStart& start : starts_) current_.push_back(start.params);
  }

  int training_starts() const { return static_cast<int>(train_rows_.size()); }

  // The mean NME over the held-out starts of the current estimates.
  double held_out_nme() const {
    return held_out_nme([&](int r) { return current_[r]; });
  }

  // Trains `stage` on every start's current estimate (the ridge that does best on the held-out
  // faces, then refitted on all of them), moves the estimates by it, and returns the ridge and
  // the held-out NME it gave.
  std::pair<double, double> train_stage(StartRegressorStage& stage, const std::vector<double>& ridge_candidates) {
    const int n = static_cast<int>(starts_.size());
    const int d = StartRegressor::feature_size(stage.kind, stage.crop_size, shape_model_.num_points());
    Eigen::MatrixXf X(n, d), Y(n, kPoseOutputs + shape_modes_);
#pragma omp parallel for schedule(dynamic, 16)
    for (int r = 0; r < n; ++r) {
      const TrainingView& view = views_[starts_[r].view];
      X.row(r) = StartRegressor::features(stage, view.image, current_[r], shape_model_).transpose();
      Y.row(r) = stage_target(current_[r], view.truth, stage.model_to_crop, shape_modes_, shape_model_).transpose();
    }
    RegressionSums sums(X, Y, train_rows_);
    double best_nme = 0.0, best_lambda = ridge_candidates.front();
    for (double lambda : ridge_candidates) {
      if (held_rows_.empty()) break;
      const Eigen::MatrixXf W = fit_ridge(sums, lambda);
      const double nme = held_out_nme([&](int r) { return moved(W, X, r, stage.model_to_crop); });
      if (lambda == ridge_candidates.front() || nme < best_nme) {
        best_nme = nme;
        best_lambda = lambda;
      }
    }
    if (!held_rows_.empty()) sums += RegressionSums(X, Y, held_rows_);
    stage.weights = fit_ridge(sums, best_lambda);
    for (int r = 0; r < n; ++r) current_[r] = moved(stage.weights, X, r, stage.model_to_crop);
    return {best_lambda, best_nme};
  }

 private:
  ShapeParameters moved(const Eigen::MatrixXf& weights, const Eigen::MatrixXf& X, int r,
                        const SimilarityTransform& model_to_crop) const {
    return apply_stage_output(predict(weights, X.row(r).transpose()), current_[r], model_to_crop, shape_modes_,
                              shape_model_);
  }

  template <typename Estimate>
  double held_out_nme(const Estimate& estimate) const {
    double sum = 0.0;
    for (int r : held_rows_) {
      const ShapeParameters e = estimate(r);
      sum += inter_ocular_nme(shape_model_.instance(e.params, e.pose), views_[starts_[r].view].truth);
    }
    return held_rows_.empty() ? 0.0 : sum / static_cast<double>(held_rows_.size());
  }

  std::vector<TrainingView> views_;
  std::vector<TrainingStart> starts_;
  const ShapeModel& shape_model_;
  int shape_modes_;
  std::vector<int> train_rows_, held_rows_;
  std::vector<ShapeParameters> current_;
};

}  // namespace

void StartRegressorOptions::validate() const {
  if (global_stages < 0 || local_stages < 0 || global_stages + local_stages < 1 || global_stages + local_stages > 10)
    throw Error("start regressor options: between 1 and 10 stages in all are needed");
  for (int c : {crop_size, local_crop_size})
    if (c < 32 || c > 256 || c % 8 != 0)
      throw Error("start regressor options: crop sizes must be multiples of 8 in [32, 256]");
  for (double f : {face_fraction, local_face_fraction})
    if (!(f > 0.2 && f <= 1.0)) throw Error("start regressor options: face fractions must be in (0.2, 1]");
  if (shape_modes < 0) throw Error("start regressor options: shape_modes must be >= 0");
  if (starts_per_face < 1) throw Error("start regressor options: starts_per_face must be >= 1");
  if (!(scale_sd >= 0.0 && rotation_sd_degrees >= 0.0 && translation_sd >= 0.0))
    throw Error("start regressor options: perturbation deviations must be >= 0");
  if (ridge_candidates.empty()) throw Error("start regressor options: at least one ridge candidate is needed");
  for (double r : ridge_candidates)
    if (!(r > 0.0)) throw Error("start regressor options: ridge candidates must be positive");
}

StartRegressor::StartRegressor(int num_points, int shape_modes, std::vector<StartRegressorStage> stages)
    : num_points_(num_points), shape_modes_(shape_modes), stages_(std::move(stages)) {
  for (const auto& stage : stages_) {
    const int d = feature_size(stage.kind, stage.crop_size, num_points_);
    if (stage.weights.rows() != d + 1 || stage.weights.cols() != kPoseOutputs + shape_modes_)
      throw Error("start regressor: a stage's matrix does not match its crop, the landmarks and the shape modes");
  }
}

int StartRegressor::num_stages(StartRegressorStage::Kind kind) const {
  return static_cast<int>(
      std::count_if(stages_.begin(), stages_.end(), [&](const StartRegressorStage& s) { return s.kind == kind; }));
}

int StartRegressor::feature_size(StartRegressorStage::Kind kind, int crop_size, int num_points) {
  if (kind == StartRegressorStage::Kind::Global) return static_cast<int>(make_hog(crop_size).getDescriptorSize());
  return num_points * static_cast<int>(make_local_hog().getDescriptorSize());
}

Eigen::VectorXf StartRegressor::features(const StartRegressorStage& stage, const cv::Mat& gray,
                                         const ShapeParameters& current, const ShapeModel& shape_model) {
  ReferenceFrame frame;
  frame.model_to_frame = model_to_pixels(stage);
  frame.size = cv::Size(stage.crop_size, stage.crop_size);
  const cv::Mat crop = frame.warp(gray, frame.image_to_frame(current.pose));
  std::vector<float> descriptor;
  if (stage.kind == StartRegressorStage::Kind::Global) {
    make_hog(stage.crop_size).compute(crop, descriptor);
  } else {
    // Blocks centred on the current landmarks, kept inside the crop.
    const Shape2D points = shape_model.instance(current.params, frame.model_to_frame);
    std::vector<cv::Point> locations;
    const int last = stage.crop_size - kLocalBlock;
    for (Eigen::Index i = 0; i < points.rows(); ++i)
      locations.emplace_back(std::clamp(static_cast<int>(std::lround(points(i, 0))) - kLocalBlock / 2, 0, last),
                             std::clamp(static_cast<int>(std::lround(points(i, 1))) - kLocalBlock / 2, 0, last));
    make_local_hog().compute(crop, descriptor, cv::Size(8, 8), cv::Size(0, 0), locations);
  }
  return Eigen::Map<const Eigen::VectorXf>(descriptor.data(), static_cast<long>(descriptor.size()));
}

ShapeParameters StartRegressor::refine(const cv::Mat& gray, const ShapeParameters& start,
                                       const ShapeModel& shape_model) const {
  if (empty()) return start;
  FACETRACK_CHECK(shape_model.num_points() == num_points_);
  ShapeParameters current = start;
  for (const auto& stage : stages_)
    current = apply_stage_output(predict(stage.weights, features(stage, gray, current, shape_model)), current,
                                 stage.model_to_crop, shape_modes_, shape_model);
  return current;
}

StartRegressor train_start_regressor(const std::vector<StartTrainingFace>& faces, const ShapeModel& shape_model,
                                     const StartRegressorOptions& options, StartRegressorSummary* summary,
                                     const std::function<void(int, int)>& progress) {
  options.validate();
  if (faces.size() < static_cast<std::size_t>(kStartRegressorMinFaces))
    throw Error("start regressor: at least " + std::to_string(kStartRegressorMinFaces) + " training faces are needed");
  const int shape_modes = std::min(options.shape_modes, shape_model.num_modes());
  std::vector<StartRegressorStage> stages = untrained_stages(shape_model, options);
  std::mt19937_64 rng(options.seed);
  std::vector<TrainingView> views = training_views(faces, options, rng);
  std::vector<TrainingStart> starts = training_starts(views, options, rng);
  CascadeTraining training(std::move(views), std::move(starts), shape_model, shape_modes);

  StartRegressorSummary local_summary;
  local_summary.training_starts = training.training_starts();
  local_summary.held_out_nme.push_back(training.held_out_nme());
  const int num_stages = static_cast<int>(stages.size());
  for (int index = 0; index < num_stages; ++index) {
    if (progress) progress(index, num_stages);
    const auto [ridge, nme] = training.train_stage(stages[index], options.ridge_candidates);
    local_summary.ridge.push_back(ridge);
    local_summary.held_out_nme.push_back(nme);
  }
  if (progress) progress(num_stages, num_stages);
  if (summary) *summary = local_summary;
  return StartRegressor(shape_model.num_points(), shape_modes, std::move(stages));
}

void StartRegressor::write(ModelFile& file) const {
  ByteWriter out;
  out.i32(num_points_);
  out.i32(shape_modes_);
  out.u32(static_cast<std::uint32_t>(stages_.size()));
  for (const auto& stage : stages_) {
    out.i32(stage.kind == StartRegressorStage::Kind::Global ? 0 : 1);
    out.i32(stage.crop_size);
    out.f64(stage.model_to_crop.a);
    out.f64(stage.model_to_crop.b);
    out.f64(stage.model_to_crop.tx);
    out.f64(stage.model_to_crop.ty);
    out.matrix_f32(stage.weights);
  }
  file.add(kSectionTag, kSectionVersion, out);
}

StartRegressor StartRegressor::read(const ModelFile& file) {
  ByteReader in = file.reader(kSectionTag, kSectionVersion);
  const int num_points = in.i32();
  if (num_points < 2 || num_points > 1000) in.fail("corrupt (bad landmark count)");
  const int shape_modes = in.i32();
  if (shape_modes < 0 || shape_modes > 1000) in.fail("corrupt (bad shape mode count)");
  const std::uint32_t count = in.u32();
  if (count < 1 || count > 10) in.fail("corrupt (bad stage count)");
  std::vector<StartRegressorStage> stages(count);
  for (auto& stage : stages) {
    const int kind = in.i32();
    if (kind != 0 && kind != 1) in.fail("corrupt (unknown stage kind)");
    stage.kind = kind == 0 ? StartRegressorStage::Kind::Global : StartRegressorStage::Kind::Local;
    stage.crop_size = in.i32();
    if (stage.crop_size < 32 || stage.crop_size > 256 || stage.crop_size % 8 != 0) in.fail("corrupt (bad crop size)");
    SimilarityTransform& m = stage.model_to_crop;
    m.a = in.f64();
    m.b = in.f64();
    m.tx = in.f64();
    m.ty = in.f64();
    // The crop holds the mean shape (model units of order 1) in at most 256 pixels.
    if (!(m.scale() > 1e-6 && m.scale() < 1e6) || !(std::abs(m.tx) < 1e6) || !(std::abs(m.ty) < 1e6))
      in.fail("corrupt (bad crop transform)");
    stage.weights = in.matrix_f32();
    if (stage.weights.rows() != feature_size(stage.kind, stage.crop_size, num_points) + 1 ||
        stage.weights.cols() != kPoseOutputs + shape_modes)
      in.fail("corrupt (a stage's size does not match its crop)");
    if (!stage.weights.allFinite()) in.fail("corrupt (non-finite regression weights)");
  }
  in.expect_end();
  return StartRegressor(num_points, shape_modes, std::move(stages));
}

}  // namespace facetrack
