#pragma once
// Model file inputs with their CRC-32 repaired: a mutated file would almost always fail the
// checksum, and the section readers behind it would never see the mutation.

#include <zlib.h>

#include <vector>

#include "fuzz_support.hpp"

namespace facetrack::fuzz {

// Writes the input with its last 4 bytes replaced by the CRC-32 of the bytes before them (the
// container's checksum, docs/model-format.md); inputs shorter than that are written as they are.
inline std::filesystem::path write_model_input(const std::string& name, const std::uint8_t* data, std::size_t size) {
  std::vector<std::uint8_t> bytes(data, data + size);
  if (bytes.size() >= 4) {
    const std::size_t end = bytes.size() - 4;
    const auto crc = static_cast<std::uint32_t>(crc32(crc32(0L, Z_NULL, 0), bytes.data(), static_cast<uInt>(end)));
    for (int k = 0; k < 4; ++k) bytes[end + static_cast<std::size_t>(k)] = static_cast<std::uint8_t>(crc >> (8 * k));
  }
  return write_input(name, bytes.data(), bytes.size());
}

}  // namespace facetrack::fuzz
