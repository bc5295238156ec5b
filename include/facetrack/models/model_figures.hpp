#pragma once
// Pictures of trained models, for documentation and for checking a model by eye.

#include <opencv2/core.hpp>

namespace facetrack {

class TextureModel;

// The mean shape in the texture frame with its triangulation, landmarks and the eye/lip mask,
// enlarged `zoom` times (BGR).
cv::Mat draw_shape_figure(const TextureModel& model, int zoom = 6);

// The mean texture and, for the first `modes` modes, the mean -/+ 2 standard deviations,
// in a grid (one mode a row), enlarged `zoom` times (BGR).
cv::Mat draw_texture_figure(const TextureModel& model, int modes = 3, int zoom = 4);

}  // namespace facetrack
