#include "logistic.hpp"

#include <cmath>

#include "cpu_features.hpp"
#if FACETRACK_HAS_AVX2_KERNELS
#include <immintrin.h>
#endif

namespace facetrack::detail {

namespace {

void logistic_scalar(float* values, int count, float alpha, float beta) {
  for (int k = 0; k < count; ++k) values[k] = 1.0f / (1.0f + std::exp(-(alpha * values[k] + beta)));
}

#if FACETRACK_HAS_AVX2_KERNELS
// exp(x) for 8 floats: x = n ln 2 + r with |r| <= ln 2 / 2 (ln 2 split in two for the
// subtraction to be exact), exp(r) by its degree-7 Taylor-like minimax polynomial (the Cephes
// library's expf coefficients), and 2^n made in the exponent bits. x is clamped to
// [-87, 88], where the result is still a normal float (the logistic is 1 or 0 to float beyond).
__attribute__((target("avx2,fma"))) inline __m256 exp8(__m256 x) {
  x = _mm256_min_ps(_mm256_max_ps(x, _mm256_set1_ps(-87.0f)), _mm256_set1_ps(88.0f));
  const __m256 n = _mm256_round_ps(_mm256_mul_ps(x, _mm256_set1_ps(1.44269504088896341f)),
                                   _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
  __m256 r = _mm256_fnmadd_ps(n, _mm256_set1_ps(0.693359375f), x);
  r = _mm256_fnmadd_ps(n, _mm256_set1_ps(-2.12194440e-4f), r);
  __m256 p = _mm256_set1_ps(1.9875691500e-4f);
  p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(1.3981999507e-3f));
  p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(8.3334519073e-3f));
  p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(4.1665795894e-2f));
  p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(1.6666665459e-1f));
  p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(5.0000001201e-1f));
  p = _mm256_fmadd_ps(p, _mm256_mul_ps(r, r), _mm256_add_ps(r, _mm256_set1_ps(1.0f)));
  const __m256i exponent = _mm256_slli_epi32(_mm256_add_epi32(_mm256_cvtps_epi32(n), _mm256_set1_epi32(127)), 23);
  return _mm256_mul_ps(p, _mm256_castsi256_ps(exponent));
}

__attribute__((target("avx2,fma"))) void logistic_avx2(float* values, int count, float alpha, float beta) {
  const __m256 a = _mm256_set1_ps(-alpha), b = _mm256_set1_ps(-beta), one = _mm256_set1_ps(1.0f);
  int k = 0;
  for (; k + 8 <= count; k += 8) {
    const __m256 e = exp8(_mm256_fmadd_ps(a, _mm256_loadu_ps(values + k), b));
    _mm256_storeu_ps(values + k, _mm256_div_ps(one, _mm256_add_ps(one, e)));
  }
  logistic_scalar(values + k, count - k, alpha, beta);
}
#endif

}  // namespace

void logistic_in_place(float* values, int count, float alpha, float beta) {
#if FACETRACK_HAS_AVX2_KERNELS
  if (cpu_has_avx2_fma()) return logistic_avx2(values, count, alpha, beta);
#endif
  logistic_scalar(values, count, alpha, beta);
}

}  // namespace facetrack::detail
