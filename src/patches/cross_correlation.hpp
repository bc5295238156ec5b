#pragma once
// Normalised cross-correlation of a small template over a small region (private to
// facetrack_patches). The same values as cv::matchTemplate(..., TM_CCOEFF_NORMED) for a
// zero-mean template, computed directly: for response maps of a few hundred positions the
// direct sum is several times faster than OpenCV's DFT path, and allocates nothing but `out`.

#include <opencv2/core.hpp>

namespace facetrack::detail {

// region: CV_32F, (window + size - 1)^2; templ: CV_32F size x size with zero mean; out: CV_32F
// window x window (allocated if needed). A flat patch of the region gives 0.
void normalised_cross_correlation(const cv::Mat& region, const cv::Mat& templ, cv::Mat& out);
// The same with the template's norm given (template_norm(templ), computed once per template).
void normalised_cross_correlation(const cv::Mat& region, const cv::Mat& templ, double template_norm, cv::Mat& out);
// sqrt(sum of the squared weights), summed in double in row-major order.
double template_norm(const cv::Mat& templ);

}  // namespace facetrack::detail
