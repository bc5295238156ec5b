#pragma once
// The model file container shared by every model (docs/model-format.md).
//
// A file is a magic string, a format version, a list of tagged sections and a CRC-32 of all
// that precedes it. All numbers are little-endian. Each model type writes its own section
// (with its own section version) through a ByteWriter and reads it back through a checked
// ByteReader (byte_io.hpp); the container knows nothing about what is inside a section. Each
// model class names its section by a constant, e.g. ShapeModel::kSectionTag.

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "facetrack/core/byte_io.hpp"
#include "facetrack/core/section_tag.hpp"

namespace facetrack {

struct ModelSection {
  SectionTag tag{};
  std::uint32_t version = 1;
  std::vector<std::uint8_t> payload;
};

class ModelFile {
 public:
  static constexpr std::array<char, 8> kMagic{{'F', 'T', 'M', 'O', 'D', 'E', 'L', '\x1a'}};
  static constexpr std::uint32_t kFormatVersion = 1;

  // Adds (or replaces) a section.
  void add(const SectionTag& tag, std::uint32_t version, const ByteWriter& payload);
  bool has(const SectionTag& tag) const;
  // The section, or Error naming the file and the missing tag.
  const ModelSection& section(const SectionTag& tag) const;
  // A reader over the section's payload; throws Error if its version is newer than
  // `max_version` (written by a newer facetrack).
  ByteReader reader(const SectionTag& tag, std::uint32_t max_version) const;
  const std::vector<ModelSection>& sections() const { return sections_; }

  // Writes to a temporary name in the same folder, then renames over `path`
  // (write_file_atomically, output_file.hpp).
  void save(const std::filesystem::path& path) const;
  // Reads and checks a file: magic, version, section sizes, checksum. Throws Error with the
  // file name and what is wrong: not a facetrack model, newer format, truncated, corrupt, or
  // larger than kMaxInputFileBytes (input_file.hpp).
  static ModelFile load(const std::filesystem::path& path);

  // The file name used in error messages (set by load()).
  const std::string& source() const { return source_; }

 private:
  std::vector<ModelSection> sections_;
  std::string source_ = "<memory>";
};

}  // namespace facetrack
