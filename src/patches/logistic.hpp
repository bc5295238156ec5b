#pragma once
// The patch experts' calibration (paper eq. 3) over a response map, private to facetrack_patches.

namespace facetrack::detail {

// values[k] = 1 / (1 + exp(-(alpha values[k] + beta))) for k < count, in place. On a CPU with
// AVX2 and FMA, eight at a time with a polynomial exp (relative error about 2e-7, against
// the scalar expf's 1e-7: the maps' probabilities agree to 1e-6); elsewhere std::exp.
void logistic_in_place(float* values, int count, float alpha, float beta);

}  // namespace facetrack::detail
