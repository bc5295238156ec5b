#include "cross_correlation.hpp"

#include <algorithm>
#include <cmath>
#include <vector>
#if defined(__GNUC__) && defined(__x86_64__)
#include <immintrin.h>
#endif

#include "facetrack/core/check.hpp"

namespace facetrack::detail {

namespace {

// The correlation's multiply-adds (most of a fit's time), over the region flattened row-major
// with stride `side`: flat output k = r * side + c gets sum_ij t_ij in[k + i side + j]. Running
// k over whole rows, including the size - 1 columns past the window that are thrown away, makes
// one long contiguous loop per template entry instead of many loops of window length, which the
// compiler vectorises fully. GCC builds these functions twice, for AVX2 with FMA and for the
// baseline, and picks one at load time by the CPU, so the binary stays portable.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#define FACETRACK_CPU_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define FACETRACK_CPU_CLONES
#endif

FACETRACK_CPU_CLONES
void correlate_flat(const float* region, int side, const float* templ, int size, int count, float* out) {
  for (int k = 0; k < count; ++k) out[k] = 0.0f;
  for (int i = 0; i < size; ++i)
    for (int j = 0; j < size; ++j) {
      const float w = templ[i * size + j];
      const float* src = region + i * side + j;
      for (int k = 0; k < count; ++k) out[k] += w * src[k];
    }
}

// The same sums for windows up to kRowLanes wide, one output row at a time with its window
// positions in one AVX register: window x size^2 fused multiply-adds of 8 lanes, against the
// flat loop's ((window - 1) side + window) size^2 lanes (2.2x more for the tracker's 7 px
// window, 15x for the confidence's 1 px maps). Each lane's sum is the flat loop's AVX2 clone's,
// in the same order and fused the same way, so the values are bit for bit the same (the
// tracker's trajectory amplifies any rounding change, docs/results.md "Speed"). `region` must
// have kRowLanes - window readable floats past its end; out gets stride `side`, like the flat
// loop's. Elsewhere (no AVX2 and FMA, or not GCC/Clang on x86-64) the flat loop does it all.
constexpr int kRowLanes = 8;

#if defined(__GNUC__) && defined(__x86_64__)
#define FACETRACK_HAS_ROW_CORRELATION 1
__attribute__((target("avx2,fma"))) void correlate_rows(const float* region, int side, const float* templ, int size,
                                                        int window, float* out) {
  for (int r = 0; r < window; ++r) {
    __m256 sums = _mm256_setzero_ps();
    for (int i = 0; i < size; ++i) {
      const float* source_row = region + (r + i) * side;
      const float* template_row = templ + i * size;
      for (int j = 0; j < size; ++j)
        sums = _mm256_fmadd_ps(_mm256_set1_ps(template_row[j]), _mm256_loadu_ps(source_row + j), sums);
    }
    alignas(32) float lanes[kRowLanes];
    _mm256_store_ps(lanes, sums);
    for (int c = 0; c < window; ++c) out[r * side + c] = lanes[c];
  }
}

bool cpu_has_row_correlation() {
  static const bool has = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return has;
}
#else
#define FACETRACK_HAS_ROW_CORRELATION 0
#endif

}  // namespace

double template_norm(const cv::Mat& templ) {
  FACETRACK_CHECK(templ.type() == CV_32F && templ.isContinuous());
  double sum = 0.0;
  const float* weights = templ.ptr<float>(0);
  for (int k = 0; k < templ.rows * templ.cols; ++k) sum += static_cast<double>(weights[k]) * weights[k];
  return std::sqrt(sum);
}

void normalised_cross_correlation(const cv::Mat& region, const cv::Mat& templ, cv::Mat& out) {
  normalised_cross_correlation(region, templ, template_norm(templ), out);
}

void normalised_cross_correlation(const cv::Mat& region, const cv::Mat& templ, double template_norm, cv::Mat& out) {
  FACETRACK_CHECK(region.type() == CV_32F && templ.type() == CV_32F && region.isContinuous() && templ.isContinuous());
  const int size = templ.rows;
  const int window = region.cols - size + 1;
  FACETRACK_CHECK(region.rows == region.cols && window > 0);
  const int side = region.cols;
  // Flat positions k = r * side + c of the window's top-left corners; the last row needs only
  // its window columns, so that no patch reads past the region.
  const int count = (window - 1) * side + window;
  thread_local std::vector<float> correlation;
  correlation.resize(static_cast<std::size_t>(count));
#if FACETRACK_HAS_ROW_CORRELATION
  if (window <= kRowLanes && cpu_has_row_correlation()) {
    // A copy with the lanes' padding after it (a few hundred floats: cheap next to the sums).
    thread_local std::vector<float> padded;
    padded.resize(static_cast<std::size_t>(side) * side + kRowLanes);
    std::copy(region.ptr<float>(0), region.ptr<float>(0) + side * side, padded.begin());
    std::fill(padded.begin() + side * side, padded.end(), 0.0f);
    correlate_rows(padded.data(), side, templ.ptr<float>(0), size, window, correlation.data());
  } else
#endif
  {
    correlate_flat(region.ptr<float>(0), side, templ.ptr<float>(0), size, count, correlation.data());
  }

  // Each position's patch norm about its mean: sums of values and squares over size x size by
  // running sums (in double: the squares' sums are beyond float's exact range, and the variance
  // is their difference), first along columns then along rows.
  thread_local std::vector<double> column_sum, column_sq;
  column_sum.resize(static_cast<std::size_t>(window) * side);  // every entry is written below
  column_sq.resize(static_cast<std::size_t>(window) * side);
  const float* values = region.ptr<float>(0);
  for (int c = 0; c < side; ++c) {
    double s = 0.0, q = 0.0;
    for (int k = 0; k < size; ++k) {
      const double v = values[k * side + c];
      s += v;
      q += v * v;
    }
    for (int r = 0; r < window; ++r) {
      column_sum[static_cast<std::size_t>(r) * side + c] = s;
      column_sq[static_cast<std::size_t>(r) * side + c] = q;
      if (r + 1 < window) {
        const double out_v = values[r * side + c], in_v = values[(r + size) * side + c];
        s += in_v - out_v;
        q += in_v * in_v - out_v * out_v;
      }
    }
  }
  const double n = static_cast<double>(size) * size;
  out.create(window, window, CV_32F);
  for (int r = 0; r < window; ++r) {
    const double* cs = &column_sum[static_cast<std::size_t>(r) * side];
    const double* cq = &column_sq[static_cast<std::size_t>(r) * side];
    const float* corr = &correlation[static_cast<std::size_t>(r) * side];
    double s = 0.0, q = 0.0;
    for (int k = 0; k < size; ++k) {
      s += cs[k];
      q += cq[k];
    }
    float* o = out.ptr<float>(r);
    for (int c = 0; c < window; ++c) {
      const double variance = q - s * s / n;
      const double denominator = template_norm * std::sqrt(std::max(variance, 0.0));
      o[c] = denominator > 1e-6 * n ? static_cast<float>(corr[c] / denominator) : 0.0f;
      if (c + 1 < window) {
        s += cs[c + size] - cs[c];
        q += cq[c + size] - cq[c];
      }
    }
  }
}

}  // namespace facetrack::detail
