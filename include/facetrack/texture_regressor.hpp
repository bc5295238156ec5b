#pragma once
// A learned reading of the AAM texture: what the shape-normalised texture of the current fit says
// about where the landmarks should be.
//
// The paper's texture term (eq. 9) asks "how far is this face's texture from the appearance
// model?", and its Gauss-Newton step follows that residual's image gradient (eq. 14). On faces
// the model has not seen, most of that residual is the face's own appearance, not misalignment,
// so the step is small and partly wrong (docs/results.md, issue 4: 1-3% below the plain CLM at
// best). The regressor learns instead, from the CLM's own fits of the training faces, the linear
// map from the texture residual t - A0 to the landmark correction that those fits needed:
//
//   d = R^T [t - A0; 1]   (2L values: x0, y0, x1, y1, ... in the mean shape's model frame)
//
// Ridge regression over thousands of fits averages the faces' own appearance away and keeps what
// goes with a misplaced landmark. The fitter turns d into a texture term of eq. 8's form
// (FitOptions::texture_descent, TextureDescent::Learned).
//
// The regressor reads its own texture frame, not the model's TEXR: the whole face at a coarse
// frame (inter-ocular distance 20 px, 829 pixels) by default, which measured better for it than
// the paper's eyes and lips (docs/results.md), while the tracker keeps the eyes and lips for
// the paper's project-out term, which follows the eyelids better in video. Only the frame, the
// mask and the mean A0 of that texture model are used (it has no modes).

#include <Eigen/Core>
#include <cstdint>

#include "facetrack/geometry.hpp"
#include "facetrack/texture_model.hpp"

namespace facetrack {

class ModelFile;

class TextureRegressor {
 public:
  TextureRegressor() = default;
  // texture: the frame, mask and mean A0 the regressor reads (its modes are not used);
  // weights: (texture pixels + 1) x (2 x landmarks), the last row the bias; residual_variance:
  // per output, the variance of what the prediction left of the training fits' errors (model
  // units squared; it weights the landmarks' targets in the fit). Throws Error if the sizes are
  // impossible or a number is not finite or not positive.
  TextureRegressor(TextureModel texture, Eigen::MatrixXf weights, Eigen::VectorXf residual_variance,
                   int training_fits = 0);

  bool empty() const { return weights_.size() == 0; }
  int num_pixels() const { return empty() ? 0 : static_cast<int>(weights_.rows()) - 1; }
  int num_points() const { return static_cast<int>(weights_.cols() / 2); }
  const TextureModel& texture() const { return texture_; }
  const Eigen::MatrixXf& weights() const { return weights_; }
  const Eigen::VectorXf& residual_variance() const { return residual_variance_; }
  int training_fits() const { return training_fits_; }

  // The landmark correction (num_points() x 2, model frame) for a normalised texture residual
  // t - A0 of num_pixels() values. Throws Error if the residual has the wrong size.
  Shape2D predict(const Eigen::VectorXd& residual) const;

  static constexpr std::uint32_t kSectionVersion = 1;
  // Sections "TXRF" (the texture frame, laid out as TEXR) and "TXRG" (the regression).
  void write(ModelFile& file) const;
  static TextureRegressor read(const ModelFile& file);  // throws Error if missing or malformed

 private:
  TextureModel texture_;
  Eigen::MatrixXf weights_;
  Eigen::VectorXf residual_variance_;
  int training_fits_ = 0;
};

}  // namespace facetrack
