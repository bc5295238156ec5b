// libFuzzer harness: the avatar's landmark files, its landmark vertex list (read_landmark_indices,
// for the ICT face's vertex count and for a small mesh) and its 3D landmarks (read_landmarks_3d,
// ft-track's --landmarks-3d).

#include "facetrack/core/geometry3d.hpp"
#include "facetrack/retarget/avatar.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace facetrack;
  const auto path = fuzz::write_input("landmarks_ibug68.txt", data, size);
  fuzz::expect_error_or_success([&] { read_landmark_indices(path, 9409); });
  fuzz::expect_error_or_success([&] { read_landmark_indices(path, 70); });
  fuzz::expect_error_or_success([&] { read_landmarks_3d(path); });
  return 0;
}
