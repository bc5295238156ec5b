#pragma once
// Histograms of oriented gradients (HOG) of a texture in its frame, for the texture regressor's
// features (facetrack/models/texture_regressor.hpp, TextureFeatureOptions).
//
// Hand-written rather than cv::HOGDescriptor: that takes 8-bit images and counts every pixel of
// the window, while here the texture is a float vector over the face mask only, and a gradient
// across the mask's border would be an edge that is not in the face.

#include <Eigen/Core>

#include "facetrack/models/texture_model.hpp"

namespace facetrack::detail {

// Cells of cell_size x cell_size frame pixels tile the texture frame from its top-left corner.
int gradient_histogram_size(const TextureModel& frame, int cell_size, int orientation_bins);

// texture: one value per mask pixel of `frame` (as TextureModel::sample returns it). A pixel's
// gradient is its central difference, and only where its four neighbours are all in the mask;
// its magnitude is split between the two nearest of the unsigned orientation bins. Each cell's
// histogram is then divided by sqrt(e / 9 + 0.01), e the squared histogram norm summed over the
// 3 x 3 cells around it. Cells are in row-major order, bins innermost.
Eigen::VectorXd gradient_histograms(const TextureModel& frame, const Eigen::VectorXd& texture, int cell_size,
                                    int orientation_bins);

}  // namespace facetrack::detail
