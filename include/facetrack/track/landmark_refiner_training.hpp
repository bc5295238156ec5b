#pragma once
// Training the landmark refiner (landmark_refiner.hpp): gradient-boosted regression trees of
// Kazemi and Sullivan (2014), grown on the CLM's own fits of the training faces.
//
// Every training face (and its mirror) is fitted from a few starts near its truth, as the
// texture regressor's training does, with the still-image fit; each fit gives a crop (the fit's
// similarity to the refiner's reference) and a start (the fit's shape), and the trees learn to
// move the start to the truth. Each crop is also degraded at random (gamma and contrast, blur,
// noise, JPEG, an occluder over the jaw or the mouth) so that the trees learn pixels that
// survive what webcams and photos do to a face.
//
// The trees are grown as dlib's shape_predictor_trainer grows them (the same random pixel pools,
// split candidates, split score and shrunk leaf means), but from our starts: dlib's trainer
// always starts from its mean shape and blends of other faces' shapes, and a cascade trained so
// does not gain from a fit's start (docs/results.md, "Refinement after the fit";
// docs/dependencies.md).

#include <cstdint>
#include <functional>
#include <vector>

#include "facetrack/core/dataset.hpp"
#include "facetrack/core/landmarks.hpp"
#include "facetrack/fit/fitter.hpp"
#include "facetrack/models/shape_model.hpp"
#include "facetrack/track/landmark_refiner.hpp"

namespace facetrack {

struct FaceModel;

// The random degradations of a training crop; each is applied with its probability.
struct RefinerAugmentationOptions {
  // Gamma in [1/max_gamma, max_gamma] (log-uniform), contrast x [0.7, 1.3], brightness +-25.
  double photometric_probability = 0.5;
  double max_gamma = 1.8;
  double blur_probability = 0.2;  // Gaussian blur, sigma in [0.5, max_blur_sigma] crop pixels
  double max_blur_sigma = 1.5;
  double noise_probability = 0.2;  // Gaussian noise, sd in [2, max_noise_sd] grey levels
  double max_noise_sd = 8.0;
  double jpeg_probability = 0.2;      // JPEG at a quality in [30, 90]
  double occluder_probability = 0.1;  // a block of flat or random grey over the jaw or the mouth

  void validate() const;  // throws Error
};

struct LandmarkRefinerTrainingOptions {
  // The crop (pixels): crop_size square, the reference shape's larger side box_side pixels in
  // its middle; the box is the unit of the normalised frame.
  int crop_size = 112;
  int box_side = 80;
  // The fits learned from: per face and per mirror, from starts whose errors are drawn as the
  // texture regressor's (each shape parameter by shape_sd of its sd, scale in log units,
  // rotation in degrees, translation in inter-ocular distances), with the fit `fit`.
  int fits_per_face = 3;
  double shape_sd = 0.6;
  double scale_sd = 0.03;
  double rotation_sd_degrees = 3.0;
  double translation_sd = 0.05;
  FitOptions fit;  // the still-image fit (clm+aam)
  // Samples per fit: the fit itself, and copies moved by a small random similarity (each crop
  // with its own degradations), more starts for the trees to learn from at no fitting cost.
  int copies_per_fit = 1;
  Mirroring mirroring;  // also learn from the mirror of every training face
  // Cross-fitting (ft-train): the faces are cut into this many folds, photos kept together
  // (photo_key), and each fold is fitted by a shape model, texture model, patch experts and
  // texture regressor trained on the other folds, so that the fits' errors are those of faces
  // the parts never saw. 1: the model's own parts fit every face (faster; but they fit their
  // own training faces better, and differently, than unseen ones). 2 folds made the training
  // fits' error that of the dev fits, but the dev figure did not move (docs/results.md).
  int cross_fit_folds = 1;
  RefinerAugmentationOptions augmentation;
  // The cascade (dlib's names and, but for its size, defaults): levels of trees_per_level trees
  // of depth tree_depth, leaves shrunk by nu; per level a pool of feature_pool_size pixels in the
  // mean shape's box grown by feature_pool_region_padding, pairs of them chosen with a preference
  // exp(-distance / lambda) for close ones, the best of test_splits random splits per node.
  int levels = 10;
  int trees_per_level = 50;
  int tree_depth = 4;
  double nu = 0.1;
  int feature_pool_size = 400;
  double lambda = 0.1;
  int test_splits = 20;
  double feature_pool_region_padding = 0.0;
  std::uint64_t seed = 1;

  void validate() const;  // throws Error
};

// What training measured, on the training fits themselves: the mean inter-ocular NME of the
// fits and of their refinement (68 points only; 0 otherwise).
struct LandmarkRefinerSummary {
  int training_fits = 0;
  double fitted_nme = 0.0;
  double refined_nme = 0.0;
};

constexpr int kLandmarkRefinerMinFaces = 20;

// One training face: its image, its truth and the fits to learn from (image pixels).
struct RefinerTrainingFace {
  cv::Mat image;
  Shape2D truth;
  std::vector<Shape2D> fits;
};

// The photo a training image shows, from its name: the name without a trailing face number
// ("afw_111076519_2" -> "afw_111076519"; "lfpw_trainset_image_0001" is kept, its number being the
// photo's). Faces of one photo go to one fold.
std::string photo_key(const std::string& name);
// The fold (0..folds-1) of every item: photos dealt out in turn in the order they first appear.
std::vector<int> cross_fit_fold_of(const std::vector<LabelledImage>& items, int folds);

// The reference of the crop: the shape model's mean, its bounding box's larger side box_side
// pixels, centred in the crop.
Shape2D refiner_reference(const ShapeModel& shape_model, int crop_size, int box_side);

// The training faces of `images` with the still-image fits from starts near their truths
// (options.fits_per_face per face and per mirror), fitted with `model`'s parts. Faces whose fits
// all fail are left out. `progress(done, total)` per image.
std::vector<RefinerTrainingFace> refiner_training_fits(const std::vector<LabelledImage>& images, const FaceModel& model,
                                                       const LandmarkRefinerTrainingOptions& options,
                                                       const std::function<void(int, int)>& progress = {});

// The cascade grown on the faces' fits. Throws Error with fewer than kLandmarkRefinerMinFaces
// faces with fits. `progress(done, total)` per level. The same inputs give the same refiner,
// however many threads run.
LandmarkRefiner train_landmark_refiner(const std::vector<RefinerTrainingFace>& faces, const ShapeModel& shape_model,
                                       const LandmarkRefinerTrainingOptions& options,
                                       LandmarkRefinerSummary* summary = nullptr,
                                       const std::function<void(int, int)>& progress = {});

// The crop of one fit of a training face, degraded as training degrades it (exposed for tests).
cv::Mat refiner_training_crop(const cv::Mat& image, const SimilarityTransform& crop_to_image, const Shape2D& truth,
                              const LandmarkRefinerTrainingOptions& options, std::uint64_t seed);

}  // namespace facetrack
