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

bool cpu_has_row_correlation() {
  static const bool has = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return has;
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
// Sums of values and of squares in double over `size` floats from each of 8 lanes' starts
// (p, p + 1, ..., p + 7), as two registers of 4 lanes each (`wide`: the upper 4 lanes too).
struct LaneSums {
  __m256d sum_low, sum_high, squares_low, squares_high;
};
__attribute__((target("avx2,fma"))) inline LaneSums row_sums(const float* p, int size, bool wide) {
  LaneSums out{_mm256_setzero_pd(), _mm256_setzero_pd(), _mm256_setzero_pd(), _mm256_setzero_pd()};
  for (int j = 0; j < size; ++j) {
    const __m256d low = _mm256_cvtps_pd(_mm_loadu_ps(p + j));
    out.sum_low = _mm256_add_pd(out.sum_low, low);
    out.squares_low = _mm256_fmadd_pd(low, low, out.squares_low);
    if (wide) {
      const __m256d high = _mm256_cvtps_pd(_mm_loadu_ps(p + j + 4));
      out.sum_high = _mm256_add_pd(out.sum_high, high);
      out.squares_high = _mm256_fmadd_pd(high, high, out.squares_high);
    }
  }
  return out;
}

__attribute__((target("avx2,fma"))) inline LaneSums add_sums(const LaneSums& a, const LaneSums& b) {
  return {_mm256_add_pd(a.sum_low, b.sum_low), _mm256_add_pd(a.sum_high, b.sum_high),
          _mm256_add_pd(a.squares_low, b.squares_low), _mm256_add_pd(a.squares_high, b.squares_high)};
}
__attribute__((target("avx2,fma"))) inline LaneSums subtract_sums(const LaneSums& a, const LaneSums& b) {
  return {_mm256_sub_pd(a.sum_low, b.sum_low), _mm256_sub_pd(a.sum_high, b.sum_high),
          _mm256_sub_pd(a.squares_low, b.squares_low), _mm256_sub_pd(a.squares_high, b.squares_high)};
}

// 4 lanes of out = correlation / (|t| sqrt(variance)), 0 where that is below 1e-6 n.
__attribute__((target("avx2,fma"))) inline __m128 normalised_lanes(__m256d sum, __m256d squares, const float* corr,
                                                                    double n, double template_norm) {
  const __m256d variance = _mm256_sub_pd(squares, _mm256_div_pd(_mm256_mul_pd(sum, sum), _mm256_set1_pd(n)));
  const __m256d deviation = _mm256_sqrt_pd(_mm256_max_pd(variance, _mm256_setzero_pd()));
  const __m256d denominator = _mm256_mul_pd(_mm256_set1_pd(template_norm), deviation);
  const __m256d ratio = _mm256_div_pd(_mm256_cvtps_pd(_mm_loadu_ps(corr)), denominator);
  const __m256d usable = _mm256_cmp_pd(denominator, _mm256_set1_pd(1e-6 * n), _CMP_GT_OQ);
  return _mm256_cvtpd_ps(_mm256_and_pd(ratio, usable));
}

// LaneSums kept in memory (a std::vector of __m256d would need 32-byte aligned allocation):
// 16 doubles, the four registers in order.
constexpr int kStoredLaneSums = 16;
__attribute__((target("avx2,fma"))) inline void store_sums(const LaneSums& sums, double* to) {
  _mm256_storeu_pd(to, sums.sum_low);
  _mm256_storeu_pd(to + 4, sums.sum_high);
  _mm256_storeu_pd(to + 8, sums.squares_low);
  _mm256_storeu_pd(to + 12, sums.squares_high);
}
__attribute__((target("avx2,fma"))) inline LaneSums load_sums(const double* from) {
  return {_mm256_loadu_pd(from), _mm256_loadu_pd(from + 4), _mm256_loadu_pd(from + 8), _mm256_loadu_pd(from + 12)};
}

// normalise_flat for windows up to kRowLanes, the window positions of a row in the lanes: each
// region row's sums over `size` columns for the 8 lane starts, then a running sum of those down
// the rows (the same sums as normalise_flat's in another order, so equal to rounding).
// `values` and `correlation` need kRowLanes - window readable floats past their ends.
__attribute__((target("avx2,fma"))) void normalise_rows(const float* values, int side, int size, int window,
                                                        double template_norm, const float* correlation, cv::Mat& out) {
  const bool wide = window > 4;
  thread_local std::vector<double> rows;
  rows.resize(static_cast<std::size_t>(side) * kStoredLaneSums);
  const auto row = [](int y) { return rows.data() + static_cast<std::size_t>(y) * kStoredLaneSums; };
  for (int y = 0; y < side; ++y) store_sums(row_sums(values + y * side, size, wide), row(y));
  LaneSums window_sums{_mm256_setzero_pd(), _mm256_setzero_pd(), _mm256_setzero_pd(), _mm256_setzero_pd()};
  for (int i = 0; i < size; ++i) window_sums = add_sums(window_sums, load_sums(row(i)));
  const double n = static_cast<double>(size) * size;
  for (int r = 0; r < window; ++r) {
    if (r > 0) {
      window_sums = add_sums(window_sums, load_sums(row(r + size - 1)));
      window_sums = subtract_sums(window_sums, load_sums(row(r - 1)));
    }
    const float* corr = correlation + r * side;
    alignas(32) float lanes[kRowLanes];
    _mm_store_ps(lanes, normalised_lanes(window_sums.sum_low, window_sums.squares_low, corr, n, template_norm));
    if (wide)
      _mm_store_ps(lanes + 4, normalised_lanes(window_sums.sum_high, window_sums.squares_high, corr + 4, n, template_norm));
    std::copy(lanes, lanes + window, out.ptr<float>(r));
  }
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
  // Flat positions k = r * side + c of the window's top-left corners; the last row needs only
  // its window columns, so that no patch reads past the region (the row kernels' lanes read up
  // to kRowLanes - window floats further, hence the padding).
  const int count = (window - 1) * side + window;
  thread_local std::vector<float> correlation;
  correlation.resize(static_cast<std::size_t>(count) + kRowLanes);
#if FACETRACK_HAS_ROW_CORRELATION
  if (window <= kRowLanes && cpu_has_row_correlation()) {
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
