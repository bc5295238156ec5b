// libFuzzer harness: iBUG .pts files (read_pts), as ft-train's and ft-eval's datasets read them,
// and without a point count.

#include "facetrack/core/landmarks.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace facetrack;
  const auto path = fuzz::write_input("input.pts", data, size);
  fuzz::expect_error_or_success([&] { read_pts(path); });
  fuzz::expect_error_or_success([&] { read_pts(path, 0); });
  return 0;
}
