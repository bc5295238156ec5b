#pragma once
// A learned reading of the AAM texture: what the shape-normalised texture of the current fit says
// about where the landmarks should be.
//
// The paper's texture term (eq. 9) asks "how far is this face's texture from the appearance
// model?", and its Gauss-Newton step follows that residual's image gradient (eq. 14). On faces
// the model has not seen, most of that residual is the face's own appearance, not misalignment,
// so the step is small and partly wrong (docs/results.md, "CLM + AAM texture term"). The
// regressor learns instead, from the CLM's own fits of the training faces, the linear
// map from the texture residual t - A0 to the landmark correction that those fits needed:
//
//   d = R^T [f(t - A0, s); 1]   (2L values: x0, y0, x1, y1, ... in the mean shape's model frame)
//
// where f gives the features of the residual (and of the fitted shape s, below).
//
// Ridge regression over thousands of fits averages the faces' own appearance away and keeps what
// goes with a misplaced landmark. The fitter turns d into a texture term of eq. 8's form
// (FitOptions::texture_descent, TextureDescent::Learned).
//
// The regressor reads its own texture frame, not the model's TEXR: by default the whole face at
// a coarse frame (TextureRegressorTrainingOptions::texture), which measured better for it than
// the paper's eyes and lips, while the tracker keeps the eyes and lips for the paper's
// project-out term, which follows the eyelids better in video (docs/results.md). Only the frame, the
// mask and the mean A0 of that texture model are used (it has no modes).
//
// Its features are the residual's intensities and, by default, histograms of the texture's
// oriented gradients over small cells of that frame (TextureFeatureOptions), the features of
// HOG-AAMs (Antonakos et al., 2014): an edge's direction says which way a misplaced contour
// lies, whatever the skin's brightness, and the linear map reads it better from histograms
// than from the raw intensities (docs/results.md, "Its features"). By default the features also
// hold the fitted shape (TextureFeatureOptions::shape_weight), so that the map can learn the
// corrections that go with where a fit ends, as a shape-indexed regressor does.

#include <Eigen/Core>
#include <cstdint>
#include <string>

#include "facetrack/core/geometry.hpp"
#include "facetrack/core/section_tag.hpp"
#include "facetrack/models/texture_model.hpp"

namespace facetrack {

class ModelFile;

// What the regressor reads from a texture. Its weights are trained for one choice, so the choice
// is stored with them.
struct TextureFeatureOptions {
  // Beside the intensities, histograms of oriented gradients of the normalised texture t over
  // square cells of its frame, each cell's histogram divided by the gradient energy of the 3 x 3
  // cells around it (so that the histograms do not follow the contrast). The layout is not
  // tuned to a point: nearby cell sizes, bin counts and weights measure the same
  // (docs/results.md, "Its features").
  bool gradient_histograms = true;
  int cell_size = 4;         // frame pixels per side of a cell
  int orientation_bins = 9;  // unsigned orientations, over 180 degrees
  // The histograms' scale against the intensities: both go through one ridge penalty.
  double histogram_weight = 3.0;
  // Beside the texture, the fitted shape itself: its landmarks aligned to the frame's reference
  // shape by a similarity, less that shape, in inter-ocular distances, times this weight (0: not
  // read). What a fit needs depends on where it is as well as on what it sees: the CLM's errors
  // go with the shape it ends in (it holds open mouths and long jaws towards the mean shape).
  // At 10 for both regressors the fit-split model's dev split 3.23% -> 3.21% (113 photos better,
  // 86 worse; the jaw and lips gain most); 5 and 30 gained less (docs/results.md, "The fitted
  // shape as the texture regressors' features"). Regressors stored before it (TXRG version 2)
  // read 0.
  double shape_weight = 10.0;

  void validate() const;  // throws Error
};

// "intensities" or "intensities + gradient histograms (4 px cells, 9 bins, weight 3)".
std::string to_string(const TextureFeatureOptions& features);

// The tags of a regressor's two sections: its regression and the texture frame it reads. A model
// may hold more than one regressor (FaceModel's fine texture regressor is TXR2 and TXF2).
struct TextureRegressorTags {
  SectionTag regression = make_tag("TXRG");
  SectionTag texture_frame = make_tag("TXRF");
};

class TextureRegressor {
 public:
  TextureRegressor() = default;
  // texture: the frame, mask and mean A0 the regressor reads (its modes are not used);
  // features: what it reads (num_features(texture, features) values); weights: (features + 1) x
  // (2 x landmarks), the last row the bias; residual_variance: per output, the variance of what
  // the prediction left of the training fits' errors (model units squared; it weights the
  // landmarks' targets in the fit). Throws Error if the sizes are impossible or a number is not
  // finite or not positive.
  TextureRegressor(TextureModel texture, TextureFeatureOptions features, Eigen::MatrixXf weights,
                   Eigen::VectorXf residual_variance, int training_fits = 0);

  // The length of the feature vector for this frame and choice of features, and the features of
  // a normalised texture residual t - A0 (one value per pixel of the frame's mask) sampled at the
  // landmarks `fitted` (in any frame: only its shape is read): the residual, then the weighted
  // gradient histograms of t if chosen, then the weighted shape features if chosen. Throws Error
  // if the residual has the wrong size, or `fitted` the wrong number of landmarks when it is read.
  static int num_features(const TextureModel& texture, const TextureFeatureOptions& features);
  static Eigen::VectorXd compute_features(const TextureModel& texture, const TextureFeatureOptions& features,
                                          const Eigen::VectorXd& residual, const Shape2D& fitted);

  bool empty() const { return weights_.size() == 0; }
  int num_pixels() const { return texture_.num_pixels(); }
  int num_features() const { return empty() ? 0 : static_cast<int>(weights_.rows()) - 1; }
  int num_points() const { return static_cast<int>(weights_.cols() / 2); }
  const TextureModel& texture() const { return texture_; }
  const TextureFeatureOptions& feature_options() const { return features_; }
  const Eigen::MatrixXf& weights() const { return weights_; }
  const Eigen::VectorXf& residual_variance() const { return residual_variance_; }
  int training_fits() const { return training_fits_; }

  // compute_features() with this regressor's frame and options.
  Eigen::VectorXd features(const Eigen::VectorXd& residual, const Shape2D& fitted) const {
    return compute_features(texture_, features_, residual, fitted);
  }
  // The landmark correction (num_points() x 2, model frame) for a normalised texture residual
  // t - A0 of num_pixels() values sampled at the landmarks `fitted`. Throws Error if the residual
  // has the wrong size (or `fitted`, as compute_features).
  Shape2D predict(const Eigen::VectorXd& residual, const Shape2D& fitted) const;

  // Version 3 adds the shape features' weight; version 2 (feature options without it) and 1
  // (intensities only) are still read.
  static constexpr std::uint32_t kSectionVersion = 3;
  // Two sections: the regression, and the texture frame it reads (laid out as
  // TextureModel::kSectionTag, version 1).
  static constexpr SectionTag kSectionTag = TextureRegressorTags{}.regression;
  static constexpr SectionTag kTextureFrameTag = TextureRegressorTags{}.texture_frame;
  void write(ModelFile& file, const TextureRegressorTags& tags = {}) const;
  // Throws Error if missing or malformed.
  static TextureRegressor read(const ModelFile& file, const TextureRegressorTags& tags = {});

 private:
  TextureModel texture_;
  TextureFeatureOptions features_;
  Eigen::MatrixXf weights_;
  Eigen::VectorXf residual_variance_;
  int training_fits_ = 0;
};

}  // namespace facetrack
