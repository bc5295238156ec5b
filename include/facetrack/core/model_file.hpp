#pragma once
// The model file container shared by every model (docs/model-format.md).
//
// A file is a magic string, a format version, a list of tagged sections and a CRC-32 of all
// that precedes it. All numbers are little-endian. Each model type writes its own section
// (with its own section version) through a ByteWriter and reads it back through a checked
// ByteReader; the container knows nothing about what is inside a section.

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace facetrack {

// Appends little-endian values to a byte buffer.
class ByteWriter {
 public:
  void u32(std::uint32_t value);
  void i32(std::int32_t value);
  void u64(std::uint64_t value);
  void f32(float value);
  void f64(double value);
  void string(const std::string& value);  // u32 length + bytes
  // u32 rows, u32 cols, then the coefficients in column-major order as f64 or f32.
  void matrix_f64(const Eigen::MatrixXd& m);
  void matrix_f32(const Eigen::MatrixXf& m);
  void vector_i32(const std::vector<int>& values);  // u32 count + values

  const std::vector<std::uint8_t>& bytes() const { return bytes_; }

 private:
  void raw(const void* data, std::size_t size);
  std::vector<std::uint8_t> bytes_;
};

// Reads little-endian values from a byte buffer, checking every read against its end. Errors
// name `context` (the file and section), e.g. "model.ftm, section SHAP: truncated".
class ByteReader {
 public:
  ByteReader(const std::vector<std::uint8_t>& bytes, std::string context);

  std::uint32_t u32();
  std::int32_t i32();
  std::uint64_t u64();
  float f32();
  double f64();
  std::string string();
  Eigen::MatrixXd matrix_f64();
  Eigen::MatrixXf matrix_f32();
  std::vector<int> vector_i32();

  // Throws Error unless every byte was read (a section longer than its reader expects is as
  // suspect as a shorter one).
  void expect_end() const;
  // Throws Error with the context prepended.
  [[noreturn]] void fail(const std::string& what) const;
  const std::string& context() const { return context_; }

 private:
  void raw(void* data, std::size_t size);
  std::size_t read_count(std::size_t element_size);
  const std::vector<std::uint8_t>& bytes_;
  std::size_t offset_ = 0;
  std::string context_;
};

using SectionTag = std::array<char, 4>;
SectionTag make_tag(const char (&text)[5]);
std::string tag_string(const SectionTag& tag);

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

  // Writes to a temporary name in the same folder, then renames over `path`.
  void save(const std::filesystem::path& path) const;
  // Reads and checks a file: magic, version, section sizes, checksum. Throws Error with the
  // file name and what is wrong: not a facetrack model, newer format, truncated, corrupt.
  static ModelFile load(const std::filesystem::path& path);

  // The file name used in error messages (set by load()).
  const std::string& source() const { return source_; }

 private:
  std::vector<ModelSection> sections_;
  std::string source_ = "<memory>";
};

// The file that writing `path` through a temporary name and a rename replaces: the target of a
// symbolic link (so that the link stays a link), else `path` itself. Throws Error when that
// file's folder does not exist, or when it exists and is not a regular file (a folder, a device,
// a pipe), which the rename would destroy, or is read-only (no write permission for anyone:
// root could replace it, but its owner meant it to be kept, like the shared data).
std::filesystem::path output_file(const std::filesystem::path& path);

// Throws Error ("<path>: <what> is a folder" / "is not a regular file" / "not found") unless
// `path` is a regular file (or a link to one): a device such as /dev/zero or a pipe would be
// read forever.
void require_regular_file(const std::filesystem::path& path, const std::string& what);

// Throws Error("<path>:<line>: <what>"), or "<path>: <what>" for line 0: how the text readers
// name the place of a problem in a file.
[[noreturn]] void throw_file_error(const std::filesystem::path& path, std::size_t line, const std::string& what);

// Temporary files that a SIGINT or SIGTERM must not leave behind: the writers register them
// while they are open, and install_interrupt_cleanup() (called once by each tool) removes the
// registered ones when such a signal arrives, then lets the signal end the process. At most 16
// at once; beyond that a file is simply not registered.
void register_temporary_file(const std::filesystem::path& path);
void unregister_temporary_file(const std::filesystem::path& path);
void install_interrupt_cleanup();

// Writes `bytes` to output_file(path) through a temporary file in the same folder and a rename,
// so that a failure never leaves a truncated file or clobbers an existing one. Throws Error.
void write_file_atomically(const std::filesystem::path& path, const std::vector<std::uint8_t>& bytes);
void write_file_atomically(const std::filesystem::path& path, const std::string& text);

}  // namespace facetrack
