#pragma once
// Drawing landmarks on images, for overlays people look at.

#include <opencv2/core.hpp>

#include "facetrack/core/geometry.hpp"

namespace facetrack {

// Draws a 68-point shape onto a BGR image: the contours of jaw, brows, nose, eyes and lips as
// lines, and the points as dots, scaled to the face's size.
void draw_landmarks(cv::Mat& bgr, const Shape2D& shape, const cv::Scalar& colour = {0, 255, 0});

}  // namespace facetrack
