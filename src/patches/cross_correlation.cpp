#include "cross_correlation.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <vector>

namespace facetrack::detail {

void normalised_cross_correlation(const cv::Mat& region, const cv::Mat& templ, cv::Mat& out) {
  assert(region.type() == CV_32F && templ.type() == CV_32F && region.isContinuous());
  const int size = templ.rows;
  const int window = region.cols - size + 1;
  assert(region.rows == region.cols && window > 0);
  out.create(window, window, CV_32F);
  out.setTo(0);

  // Correlation: for every template row and column, add a shifted copy of a region row to every
  // output row. The innermost loop runs along an output row, contiguous, so it vectorises.
  for (int i = 0; i < size; ++i) {
    const float* t = templ.ptr<float>(i);
    for (int r = 0; r < window; ++r) {
      const float* in = region.ptr<float>(r + i);
      float* o = out.ptr<float>(r);
      for (int j = 0; j < size; ++j) {
        const float w = t[j];
        const float* src = in + j;
        for (int c = 0; c < window; ++c) o[c] += w * src[c];
      }
    }
  }

  // Each position's patch norm about its mean: sums of values and squares over size x size by
  // running sums, first along columns then along rows.
  const int side = region.cols;
  thread_local std::vector<double> column_sum, column_sq;
  column_sum.assign(static_cast<std::size_t>(window) * side, 0.0);
  column_sq.assign(static_cast<std::size_t>(window) * side, 0.0);
  for (int c = 0; c < side; ++c) {
    double s = 0.0, q = 0.0;
    for (int k = 0; k < size; ++k) {
      const double v = region.at<float>(k, c);
      s += v;
      q += v * v;
    }
    for (int r = 0; r < window; ++r) {
      column_sum[static_cast<std::size_t>(r) * side + c] = s;
      column_sq[static_cast<std::size_t>(r) * side + c] = q;
      if (r + 1 < window) {
        const double out_v = region.at<float>(r, c), in_v = region.at<float>(r + size, c);
        s += in_v - out_v;
        q += in_v * in_v - out_v * out_v;
      }
    }
  }
  double template_norm = 0.0;
  for (int i = 0; i < size; ++i)
    for (int j = 0; j < size; ++j) template_norm += static_cast<double>(templ.at<float>(i, j)) * templ.at<float>(i, j);
  template_norm = std::sqrt(template_norm);
  const double n = static_cast<double>(size) * size;
  for (int r = 0; r < window; ++r) {
    const double* cs = &column_sum[static_cast<std::size_t>(r) * side];
    const double* cq = &column_sq[static_cast<std::size_t>(r) * side];
    double s = 0.0, q = 0.0;
    for (int k = 0; k < size; ++k) {
      s += cs[k];
      q += cq[k];
    }
    float* o = out.ptr<float>(r);
    for (int c = 0; c < window; ++c) {
      const double variance = q - s * s / n;
      const double denominator = template_norm * std::sqrt(std::max(variance, 0.0));
      o[c] = denominator > 1e-6 * n ? static_cast<float>(o[c] / denominator) : 0.0f;
      if (c + 1 < window) {
        s += cs[c + size] - cs[c];
        q += cq[c + size] - cq[c];
      }
    }
  }
}

}  // namespace facetrack::detail
