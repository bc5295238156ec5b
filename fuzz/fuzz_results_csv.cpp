// libFuzzer harness: the per-image results CSV (read_image_results_csv), as ft-eval reads it;
// what reads is written back and must read back the same.

#include "facetrack/core/check.hpp"
#include "facetrack/core/results_csv.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace facetrack;
  const auto path = fuzz::write_input("input.csv", data, size);
  std::vector<ImageResult> results;
  try {
    results = read_image_results_csv(path);
  } catch (const Error&) {
    return 0;
  }
  write_image_results_csv(fuzz::work_folder() / "again.csv", results);
  const std::vector<ImageResult> back = read_image_results_csv(fuzz::work_folder() / "again.csv");
  FACETRACK_CHECK(back.size() == results.size());
  for (std::size_t i = 0; i < results.size(); ++i) {
    FACETRACK_CHECK(back[i].file == results[i].file && back[i].success == results[i].success);
    if (results[i].success)
      FACETRACK_CHECK(
          ((back[i].shape - results[i].shape).cwiseAbs().array() <= 1e-4 * (1.0 + results[i].shape.cwiseAbs().array()))
              .all());
  }
  return 0;
}
