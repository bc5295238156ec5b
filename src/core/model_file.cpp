#include "facetrack/core/model_file.hpp"

#include <zlib.h>

#include <algorithm>
#include <cstring>
#include <string_view>

#include "facetrack/core/error.hpp"
#include "facetrack/core/file_error.hpp"
#include "facetrack/core/input_file.hpp"
#include "facetrack/core/output_file.hpp"

namespace fs = std::filesystem;

namespace facetrack {

// ---------------------------------------------------------------------------------------------
// Tags

std::string tag_string(const SectionTag& tag) {
  return printable(std::string_view(tag.data(), tag.size()));
}

// ---------------------------------------------------------------------------------------------
// ModelFile

void ModelFile::add(const SectionTag& tag, std::uint32_t version, const ByteWriter& payload) {
  ModelSection section{tag, version, payload.bytes()};
  auto it = std::find_if(sections_.begin(), sections_.end(), [&](const ModelSection& s) { return s.tag == tag; });
  if (it != sections_.end())
    *it = std::move(section);
  else
    sections_.push_back(std::move(section));
}

bool ModelFile::has(const SectionTag& tag) const {
  return std::any_of(sections_.begin(), sections_.end(), [&](const ModelSection& s) { return s.tag == tag; });
}

const ModelSection& ModelFile::section(const SectionTag& tag) const {
  for (const auto& s : sections_)
    if (s.tag == tag) return s;
  throw Error(source_ + ": the model has no " + tag_string(tag) + " section");
}

ByteReader ModelFile::reader(const SectionTag& tag, std::uint32_t max_version) const {
  const ModelSection& s = section(tag);
  const std::string context = source_ + ", section " + tag_string(tag);
  if (s.version > max_version) {
    throw Error(context + ": version " + std::to_string(s.version) +
                " was written by a newer facetrack (this build reads up to " + std::to_string(max_version) + ")");
  }
  return ByteReader(s.payload, context);
}

namespace {

std::uint32_t crc32_of(const std::vector<std::uint8_t>& bytes, std::size_t size) {
  uLong crc = crc32(0L, Z_NULL, 0);
  return static_cast<std::uint32_t>(crc32(crc, bytes.data(), static_cast<uInt>(size)));
}

}  // namespace

void ModelFile::save(const fs::path& path) const {
  std::vector<std::uint8_t> bytes(kMagic.begin(), kMagic.end());
  ByteWriter header;
  header.u32(kFormatVersion);
  header.u32(static_cast<std::uint32_t>(sections_.size()));
  bytes.insert(bytes.end(), header.bytes().begin(), header.bytes().end());
  for (const auto& s : sections_) {
    bytes.insert(bytes.end(), s.tag.begin(), s.tag.end());
    ByteWriter fields;
    fields.u32(s.version);
    fields.u64(s.payload.size());
    bytes.insert(bytes.end(), fields.bytes().begin(), fields.bytes().end());
    bytes.insert(bytes.end(), s.payload.begin(), s.payload.end());
  }
  ByteWriter crc;
  crc.u32(crc32_of(bytes, bytes.size()));
  bytes.insert(bytes.end(), crc.bytes().begin(), crc.bytes().end());
  write_file_atomically(path, bytes);
}

ModelFile ModelFile::load(const fs::path& path) {
  const std::string name = path.string();
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (!fs::exists(status)) throw Error(name + ": cannot open model file (no such file)");
  if (fs::is_directory(status)) throw Error(name + ": is a folder, not a model file");
  // A device such as /dev/zero would never end; a pipe cannot be checked before it is read.
  if (!fs::is_regular_file(status)) throw Error(name + ": not a regular file, so not a model file");
  const std::vector<std::uint8_t> bytes = read_file_bytes(path, "model file");

  constexpr std::size_t kHeaderSize = kMagic.size() + 4 + 4;
  if (bytes.size() < kMagic.size() || !std::equal(kMagic.begin(), kMagic.end(), bytes.begin(),
                                                  [](char c, std::uint8_t b) { return std::uint8_t(c) == b; }))
    throw Error(name + ": not a facetrack model file (bad magic)");
  if (bytes.size() < kHeaderSize + 4) throw Error(name + ": truncated model file (header incomplete)");

  std::uint32_t version = 0;
  std::uint32_t count = 0;
  std::memcpy(&version, bytes.data() + kMagic.size(), 4);
  std::memcpy(&count, bytes.data() + kMagic.size() + 4, 4);
  if (version > kFormatVersion)
    throw Error(name + ": model format version " + std::to_string(version) +
                " was written by a newer facetrack (this build reads up to " + std::to_string(kFormatVersion) + ")");
  if (version == 0) throw Error(name + ": corrupt model file (format version 0)");

  ModelFile file;
  file.source_ = name;
  std::size_t offset = kHeaderSize;
  const std::size_t end = bytes.size() - 4;  // the CRC
  for (std::uint32_t i = 0; i < count; ++i) {
    if (end - offset < 16)
      throw Error(name + ": truncated model file (section " + std::to_string(i) + " header cut off)");
    ModelSection s;
    std::memcpy(s.tag.data(), bytes.data() + offset, 4);
    std::memcpy(&s.version, bytes.data() + offset + 4, 4);
    std::uint64_t size = 0;
    std::memcpy(&size, bytes.data() + offset + 8, 8);
    offset += 16;
    if (size > end - offset)
      throw Error(name + ": truncated model file (section " + tag_string(s.tag) + " claims " + std::to_string(size) +
                  " bytes, " + std::to_string(end - offset) + " remain)");
    s.payload.assign(bytes.begin() + offset, bytes.begin() + offset + size);
    offset += size;
    file.sections_.push_back(std::move(s));
  }
  if (offset != end)
    throw Error(name + ": corrupt model file (" + std::to_string(end - offset) + " stray bytes after the sections)");
  std::uint32_t stored_crc = 0;
  std::memcpy(&stored_crc, bytes.data() + end, 4);
  if (stored_crc != crc32_of(bytes, end)) throw Error(name + ": corrupt model file (checksum mismatch)");
  return file;
}

}  // namespace facetrack
