#pragma once
// Whether this CPU runs the AVX2 + FMA kernels of facetrack_patches (private): they are built
// for it with function attributes and chosen at run time, so that the library stays baseline
// x86-64 (elsewhere the portable loops run).

namespace facetrack::detail {

#if defined(__GNUC__) && defined(__x86_64__)
#define FACETRACK_HAS_AVX2_KERNELS 1
inline bool cpu_has_avx2_fma() {
  static const bool has = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return has;
}
#else
#define FACETRACK_HAS_AVX2_KERNELS 0
inline bool cpu_has_avx2_fma() { return false; }
#endif

}  // namespace facetrack::detail
