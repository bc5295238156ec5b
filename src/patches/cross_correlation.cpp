#include "cross_correlation.hpp"

#include <algorithm>
#include <cmath>
#include <vector>
#if defined(__GNUC__) && defined(__x86_64__)
#include <immintrin.h>
#endif

#include "cpu_features.hpp"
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

// The same sums for windows up to kRowLanes wide, with each output row's window positions in
// one AVX register: window x size^2 fused multiply-adds of 8 lanes, against the flat loop's
// ((window - 1) side + window) size^2 lanes (2.2x more for the tracker's 7 px window, 15x for
// the confidence's 1 px maps). All `Rows` output rows are summed at once, so that each template
// weight is broadcast once for all of them rather than once per row. Each lane's sum is the
// flat loop's AVX2 clone's, in the same order and fused the same way, so the values are bit for
// bit the same (the tracker's trajectory amplifies any rounding change, docs/results.md
// "Speed"). `region` must have kRowLanes - window readable floats past its end; out gets stride
// `side`, like the flat loop's. Elsewhere (no AVX2 and FMA, or not GCC/Clang on x86-64) the
// flat loop does it all.
constexpr int kRowLanes = 8;

#if defined(__GNUC__) && defined(__x86_64__)
#define FACETRACK_HAS_ROW_CORRELATION 1
template <int Rows>
__attribute__((target("avx2,fma"))) void correlate_rows(const float* region, int side, const float* templ, int size,
                                                        float* out) {
  __m256 sums[Rows];
  for (int r = 0; r < Rows; ++r) sums[r] = _mm256_setzero_ps();
  for (int i = 0; i < size; ++i) {
    const float* source_row = region + i * side;
    const float* template_row = templ + i * size;
    for (int j = 0; j < size; ++j) {
      const __m256 weight = _mm256_set1_ps(template_row[j]);
      for (int r = 0; r < Rows; ++r)
        sums[r] = _mm256_fmadd_ps(weight, _mm256_loadu_ps(source_row + r * side + j), sums[r]);
    }
  }
  for (int r = 0; r < Rows; ++r) {
    alignas(32) float lanes[kRowLanes];
    _mm256_store_ps(lanes, sums[r]);
    for (int c = 0; c < Rows; ++c) out[r * side + c] = lanes[c];
  }
}

// correlate_rows for a window known only at run time (1 to kRowLanes).
void correlate_rows(const float* region, int side, const float* templ, int size, int window, float* out) {
  switch (window) {
    case 1: return correlate_rows<1>(region, side, templ, size, out);
    case 2: return correlate_rows<2>(region, side, templ, size, out);
    case 3: return correlate_rows<3>(region, side, templ, size, out);
    case 4: return correlate_rows<4>(region, side, templ, size, out);
    case 5: return correlate_rows<5>(region, side, templ, size, out);
    case 6: return correlate_rows<6>(region, side, templ, size, out);
    case 7: return correlate_rows<7>(region, side, templ, size, out);
    default: FACETRACK_CHECK(window == kRowLanes); return correlate_rows<kRowLanes>(region, side, templ, size, out);
  }
}

#else
#define FACETRACK_HAS_ROW_CORRELATION 0
#endif

// out(r, c) = correlation(r, c) / (|t| |patch(r, c) - its mean|), 0 for a flat patch: each
// position's patch norm from its sums of values and squares over size x size by running sums
// (in double: the squares' sums are beyond float's exact range, and the variance is their
// difference), first along columns then along rows. correlation has stride `side`.
void normalise_flat(const float* values, int side, int size, int window, double template_norm,
                    const float* correlation, cv::Mat& out) {
  thread_local std::vector<double> column_sum, column_sq;
  column_sum.resize(static_cast<std::size_t>(window) * side);  // every entry is written below
  column_sq.resize(static_cast<std::size_t>(window) * side);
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

#if FACETRACK_HAS_ROW_CORRELATION
// normalise_flat for windows up to kRowLanes, with the window positions of a row in the 8 lanes
// of one float register: each region row's sums over `size` columns for the 8 lane starts, then
// a running sum of those down the rows. In float, which halves the work of double's 4 lanes:
// the values are first shifted by about their mean, so that the sums of squares stay
// near size^2 times the patch's variance and their difference with the squared sum keeps about
// 6 of float's 7 digits (a patch's mean 30 times its deviation still gives the coefficient to
// 1e-5, tests/patches). `values` and `correlation` need kRowLanes - window readable floats past
// their ends.
struct LaneSums {
  __m256 sum, squares;
};
__attribute__((target("avx2,fma"))) inline LaneSums row_sums(const float* p, int size, __m256 shift) {
  LaneSums out{_mm256_setzero_ps(), _mm256_setzero_ps()};
  for (int j = 0; j < size; ++j) {
    const __m256 v = _mm256_sub_ps(_mm256_loadu_ps(p + j), shift);
    out.sum = _mm256_add_ps(out.sum, v);
    out.squares = _mm256_fmadd_ps(v, v, out.squares);
  }
  return out;
}

// The shift above: the mean of the region's middle row, which every window position's patch
// crosses, so that it is near each patch's own mean (only that matters, not its rounding).
inline float middle_row_mean(const float* values, int side) {
  const float* row = values + (side / 2) * side;
  float sum = 0.0f;
  for (int k = 0; k < side; ++k) sum += row[k];
  return sum / static_cast<float>(side);
}

__attribute__((target("avx2,fma"))) void normalise_rows(const float* values, int side, int size, int window,
                                                        double template_norm, const float* correlation, cv::Mat& out) {
  // Each row's two sums, 8 lanes each, kept as plain floats (a std::vector of __m256 would need
  // 32-byte aligned allocation).
  thread_local std::vector<float> rows;
  rows.resize(static_cast<std::size_t>(side) * 2 * kRowLanes);
  const auto sums_of_row = [](int y) { return rows.data() + static_cast<std::size_t>(y) * 2 * kRowLanes; };
  const __m256 shift = _mm256_set1_ps(middle_row_mean(values, side));
  for (int y = 0; y < side; ++y) {
    const LaneSums sums = row_sums(values + y * side, size, shift);
    _mm256_storeu_ps(sums_of_row(y), sums.sum);
    _mm256_storeu_ps(sums_of_row(y) + kRowLanes, sums.squares);
  }
  LaneSums window_sums{_mm256_setzero_ps(), _mm256_setzero_ps()};
  for (int i = 0; i < size; ++i) {
    window_sums.sum = _mm256_add_ps(window_sums.sum, _mm256_loadu_ps(sums_of_row(i)));
    window_sums.squares = _mm256_add_ps(window_sums.squares, _mm256_loadu_ps(sums_of_row(i) + kRowLanes));
  }
  const float n = static_cast<float>(size * size);
  const __m256 inverse_n = _mm256_set1_ps(1.0f / n), norm = _mm256_set1_ps(static_cast<float>(template_norm));
  const __m256 smallest = _mm256_set1_ps(1e-6f * n), zero = _mm256_setzero_ps();
  // The lanes of the window's positions (an output row holds `window` floats, not 8).
  const __m256i store_mask = _mm256_cmpgt_epi32(_mm256_set1_epi32(window), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
  for (int r = 0; r < window; ++r) {
    if (r > 0) {
      const float* in = sums_of_row(r + size - 1);
      const float* gone = sums_of_row(r - 1);
      window_sums.sum = _mm256_sub_ps(_mm256_add_ps(window_sums.sum, _mm256_loadu_ps(in)), _mm256_loadu_ps(gone));
      window_sums.squares = _mm256_sub_ps(_mm256_add_ps(window_sums.squares, _mm256_loadu_ps(in + kRowLanes)),
                                          _mm256_loadu_ps(gone + kRowLanes));
    }
    // out = correlation / (|t| sqrt(variance)), 0 where that denominator is below 1e-6 n.
    const __m256 variance = _mm256_fnmadd_ps(_mm256_mul_ps(window_sums.sum, window_sums.sum), inverse_n,
                                             window_sums.squares);
    const __m256 denominator = _mm256_mul_ps(norm, _mm256_sqrt_ps(_mm256_max_ps(variance, zero)));
    const __m256 ratio = _mm256_div_ps(_mm256_loadu_ps(correlation + r * side), denominator);
    const __m256 usable = _mm256_cmp_ps(denominator, smallest, _CMP_GT_OQ);
    _mm256_maskstore_ps(out.ptr<float>(r), store_mask, _mm256_and_ps(ratio, usable));
  }
}

// The one-position case (window 1: the fit's confidence): t . v / (|t| |v - mean v|) over the
// size^2 values, 8 at a time, in two passes (the mean, then the centred sums), no copy.
__attribute__((target("avx2,fma"))) inline float horizontal_sum(__m256 v) {
  alignas(32) float lanes[kRowLanes];
  _mm256_store_ps(lanes, v);
  float sum = 0.0f;
  for (float lane : lanes) sum += lane;
  return sum;
}

__attribute__((target("avx2,fma"))) float normalised_dot(const float* values, const float* templ, int count,
                                                         double template_norm) {
  const int blocks = count / kRowLanes * kRowLanes;
  __m256 sum_lanes = _mm256_setzero_ps();
  for (int k = 0; k < blocks; k += kRowLanes) sum_lanes = _mm256_add_ps(sum_lanes, _mm256_loadu_ps(values + k));
  float sum = horizontal_sum(sum_lanes);
  for (int k = blocks; k < count; ++k) sum += values[k];
  const float mean = sum / static_cast<float>(count);
  const __m256 mean_lanes = _mm256_set1_ps(mean);
  __m256 dot_lanes = _mm256_setzero_ps(), square_lanes = _mm256_setzero_ps();
  for (int k = 0; k < blocks; k += kRowLanes) {
    const __m256 v = _mm256_sub_ps(_mm256_loadu_ps(values + k), mean_lanes);
    dot_lanes = _mm256_fmadd_ps(_mm256_loadu_ps(templ + k), v, dot_lanes);
    square_lanes = _mm256_fmadd_ps(v, v, square_lanes);
  }
  float dot = horizontal_sum(dot_lanes), squares = horizontal_sum(square_lanes);
  for (int k = blocks; k < count; ++k) {
    const float v = values[k] - mean;
    dot += templ[k] * v;
    squares += v * v;
  }
  const double denominator = template_norm * std::sqrt(static_cast<double>(squares));
  return denominator > 1e-6 * count ? static_cast<float>(dot / denominator) : 0.0f;
}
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
  out.create(window, window, CV_32F);
#if FACETRACK_HAS_ROW_CORRELATION
  if (window == 1 && cpu_has_avx2_fma()) {
    out.at<float>(0, 0) = normalised_dot(region.ptr<float>(0), templ.ptr<float>(0), size * size, template_norm);
    return;
  }
#endif
  // Flat positions k = r * side + c of the window's top-left corners; the last row needs only
  // its window columns, so that no patch reads past the region (the row kernels' lanes read up
  // to kRowLanes - window floats further, hence the padding).
  const int count = (window - 1) * side + window;
  thread_local std::vector<float> correlation;
  correlation.resize(static_cast<std::size_t>(count) + kRowLanes);
#if FACETRACK_HAS_ROW_CORRELATION
  if (window <= kRowLanes && cpu_has_avx2_fma()) {
    // A copy with the lanes' padding after it (a few hundred floats: cheap next to the sums).
    thread_local std::vector<float> padded;
    padded.resize(static_cast<std::size_t>(side) * side + kRowLanes);
    std::copy(region.ptr<float>(0), region.ptr<float>(0) + side * side, padded.begin());
    std::fill(padded.begin() + side * side, padded.end(), 0.0f);
    correlate_rows(padded.data(), side, templ.ptr<float>(0), size, window, correlation.data());
    normalise_rows(padded.data(), side, size, window, template_norm, correlation.data(), out);
    return;
  }
#endif
  correlate_flat(region.ptr<float>(0), side, templ.ptr<float>(0), size, count, correlation.data());
  normalise_flat(region.ptr<float>(0), side, size, window, template_norm, correlation.data(), out);
}

}  // namespace facetrack::detail
