// libFuzzer harness: the model file container (ModelFile::load) on the bytes as they come (so
// mostly the magic, sizes and checksum checks), and with the checksum repaired, so that the
// section walk sees the mutations too.

#include <zlib.h>

#include <vector>

#include "facetrack/core/model_file.hpp"
#include "fuzz_model_input.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace facetrack;
  const auto raw = fuzz::write_input("raw.ftm", data, size);
  fuzz::expect_error_or_success([&] { ModelFile::load(raw); });
  const auto repaired = fuzz::write_model_input("repaired.ftm", data, size);
  fuzz::expect_error_or_success([&] {
    const ModelFile file = ModelFile::load(repaired);
    for (const ModelSection& section : file.sections()) tag_string(section.tag);
  });
  return 0;
}
