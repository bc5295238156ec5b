#pragma once
// A learned correction of the fitter's start. A face detector's box fixes where a face is only
// roughly (its boxes drift with the head's roll, the hairline and the background), and from a
// start more than a few pixels off the patch experts' response maps can lock onto the wrong
// edge, and a detector-box start leaves a heavy tail of failed fits (docs/results.md, "The
// start regressor"). This regressor moves the start before the fit.
//
// It is a short cascade of linear regressors (supervised descent, Xiong and De la Torre 2013):
// each stage warps the image into a square crop at the current pose, describes it by HOG
// (OpenCV's HOGDescriptor), and predicts by ridge regression a similarity correction of the
// pose and the first shape parameters. The first stages describe the whole crop (global stages:
// they see where the face is even from a poor start); the last ones describe a block around
// each current landmark in a finer crop (local stages: they see where each feature is). Each
// stage is trained on the previous stage's output over the training faces, from the
// detector's own boxes and from randomly perturbed ones.

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <opencv2/core.hpp>
#include <vector>

#include "facetrack/core/dataset.hpp"
#include "facetrack/core/landmarks.hpp"
#include "facetrack/core/section_tag.hpp"
#include "facetrack/models/shape_model.hpp"

namespace facetrack {

class ModelFile;

struct StartRegressorOptions {
  // Global stages: the square crop (pixels, a multiple of 8) and the mean shape's larger side in
  // it as a fraction of the crop (the rest is context, so that a start that is off by a good
  // part of the face still sees the face).
  int global_stages = 3;
  int crop_size = 64;
  double face_fraction = 0.6;
  // Local stages: a 16 x 16 px HOG block around each landmark in a crop of local_crop_size with
  // the face at local_face_fraction.
  int local_stages = 2;
  int local_crop_size = 128;
  double local_face_fraction = 0.75;
  // The shape parameters predicted (the first ones; the rest are zero for the fitter).
  int shape_modes = 25;
  // Training starts per face and per mirror: the detector's own and perturbed copies of it, by
  // these standard deviations (scale in log units, rotation in degrees, translation in units of
  // the mean shape's RMS radius, about 0.4 of the inter-ocular distance).
  int starts_per_face = 4;
  double scale_sd = 0.08;
  double rotation_sd_degrees = 8.0;
  double translation_sd = 0.12;
  Mirroring mirroring;  // also learn from the mirror of every training face
  // Ridge strength relative to the mean feature energy; the best of these on held-out faces
  // (a tenth of the training images) is used for each stage.
  std::vector<double> ridge_candidates{1e-3, 3e-3, 1e-2, 3e-2, 1e-1};
  std::uint64_t seed = 1;

  void validate() const;  // throws Error
};

// One stage of the cascade.
struct StartRegressorStage {
  enum class Kind { Global, Local } kind = Kind::Global;
  int crop_size = 0;
  // Model coordinates -> crop coordinates centred on the crop's middle.
  SimilarityTransform model_to_crop;
  // (features + 1) x (4 + shape modes); the last row is the bias. The outputs: a - 1, b, tx, ty
  // of the correction similarity in centred crop coordinates, then the shape parameters.
  Eigen::MatrixXf weights;
};

class StartRegressor {
 public:
  StartRegressor() = default;
  // Throws Error if a stage's matrix does not fit its kind, crop and the shape modes.
  StartRegressor(int num_points, int shape_modes, std::vector<StartRegressorStage> stages);

  bool empty() const { return stages_.empty(); }
  int num_stages() const { return static_cast<int>(stages_.size()); }
  int num_stages(StartRegressorStage::Kind kind) const;
  int shape_modes() const { return shape_modes_; }
  int num_points() const { return num_points_; }
  const std::vector<StartRegressorStage>& stages() const { return stages_; }

  // The start moved by every stage. `start` is a model-to-image pose with parameters (empty
  // parameters are zeros); the result has the model's full parameter count, clamped to +-3 sd.
  // An empty regressor returns `start` unchanged. `gray` is 8-bit grey.
  ShapeParameters refine(const cv::Mat& gray, const ShapeParameters& start, const ShapeModel& shape_model) const;

  // A stage's descriptor of the face at `current` (exposed for training and tests).
  static Eigen::VectorXf features(const StartRegressorStage& stage, const cv::Mat& gray, const ShapeParameters& current,
                                  const ShapeModel& shape_model);
  static int feature_size(StartRegressorStage::Kind kind, int crop_size, int num_points);

  static constexpr SectionTag kSectionTag = make_tag("SREG");
  static constexpr std::uint32_t kSectionVersion = 1;
  void write(ModelFile& file) const;                  // section kSectionTag
  static StartRegressor read(const ModelFile& file);  // throws Error if malformed

 private:
  int num_points_ = 0;
  int shape_modes_ = 0;
  std::vector<StartRegressorStage> stages_;
};

// One training face: the image, its labels, and the start the detector gave for it.
struct StartTrainingFace {
  const LabelledImage* image = nullptr;
  ShapeParameters start;
};

// What training measured: per stage the mean landmark error of the held-out starts over the
// inter-ocular distance (entry 0 is before the first stage) and the ridge chosen.
struct StartRegressorSummary {
  std::vector<double> held_out_nme;
  std::vector<double> ridge;
  int training_starts = 0;
};

// The fewest training faces train_start_regressor() accepts.
constexpr int kStartRegressorMinFaces = 20;

// Throws Error if there are fewer than kStartRegressorMinFaces faces. `progress(stage, stages)` is optional.
StartRegressor train_start_regressor(const std::vector<StartTrainingFace>& faces, const ShapeModel& shape_model,
                                     const StartRegressorOptions& options, StartRegressorSummary* summary = nullptr,
                                     const std::function<void(int, int)>& progress = {});

}  // namespace facetrack
