// libFuzzer harness: the tracking CSV (read_tracking_csv), as ft-retarget and ft-train-prior read
// it. What reads is written back and must read back the same (the one CSV rule of csv.hpp).

#include <cmath>

#include "facetrack/core/check.hpp"
#include "facetrack/core/tracking_csv.hpp"
#include "fuzz_support.hpp"

namespace {

bool same(double a, double b, double tolerance) {
  return (std::isnan(a) && std::isnan(b)) || std::abs(a - b) <= tolerance * std::max(1.0, std::abs(a));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace facetrack;
  const auto path = fuzz::write_input("input.csv", data, size);
  TrackingCsv csv;
  try {
    csv = read_tracking_csv(path);
  } catch (const Error&) {
    return 0;
  }
  // Names the writer refuses (empty, a line break cannot be in a field read back) stop here.
  try {
    write_tracking_csv(fuzz::work_folder() / "again.csv", csv);
  } catch (const Error&) {
    return 0;
  }
  const TrackingCsv back = read_tracking_csv(fuzz::work_folder() / "again.csv");
  FACETRACK_CHECK(back.coefficient_names == csv.coefficient_names);
  FACETRACK_CHECK(back.frames.size() == csv.frames.size());
  for (std::size_t i = 0; i < csv.frames.size(); ++i) {
    const FrameResult& a = csv.frames[i];
    const FrameResult& b = back.frames[i];
    FACETRACK_CHECK(a.frame == b.frame && a.success == b.success);
    FACETRACK_CHECK(same(a.timestamp, b.timestamp, 1e-6));
    if (a.success) FACETRACK_CHECK(((a.shape - b.shape).cwiseAbs().array() <= 1e-3).all());
    FACETRACK_CHECK(a.coefficients.size() == b.coefficients.size());
  }
  return 0;
}
