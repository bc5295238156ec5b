#include "facetrack/core/model_file.hpp"

#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <mutex>
#include <random>

#include "facetrack/core/error.hpp"

namespace fs = std::filesystem;

namespace facetrack {

// Values are copied byte for byte, so the host must be little-endian (every platform we build
// on is); a big-endian port would byte-swap in raw().
#if __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "facetrack model files are little-endian: a big-endian port must byte-swap in raw()"
#endif

// ---------------------------------------------------------------------------------------------
// ByteWriter

void ByteWriter::raw(const void* data, std::size_t size) {
  const auto* p = static_cast<const std::uint8_t*>(data);
  bytes_.insert(bytes_.end(), p, p + size);
}
void ByteWriter::u32(std::uint32_t v) {
  raw(&v, sizeof v);
}
void ByteWriter::i32(std::int32_t v) {
  raw(&v, sizeof v);
}
void ByteWriter::u64(std::uint64_t v) {
  raw(&v, sizeof v);
}
void ByteWriter::f32(float v) {
  raw(&v, sizeof v);
}
void ByteWriter::f64(double v) {
  raw(&v, sizeof v);
}
void ByteWriter::string(const std::string& v) {
  u32(static_cast<std::uint32_t>(v.size()));
  raw(v.data(), v.size());
}
void ByteWriter::matrix_f64(const Eigen::MatrixXd& m) {
  u32(static_cast<std::uint32_t>(m.rows()));
  u32(static_cast<std::uint32_t>(m.cols()));
  raw(m.data(), sizeof(double) * m.size());
}
void ByteWriter::matrix_f32(const Eigen::MatrixXf& m) {
  u32(static_cast<std::uint32_t>(m.rows()));
  u32(static_cast<std::uint32_t>(m.cols()));
  raw(m.data(), sizeof(float) * m.size());
}
void ByteWriter::vector_i32(const std::vector<int>& values) {
  u32(static_cast<std::uint32_t>(values.size()));
  for (int v : values) i32(v);
}

// ---------------------------------------------------------------------------------------------
// ByteReader

ByteReader::ByteReader(const std::vector<std::uint8_t>& bytes, std::string context)
    : bytes_(bytes), context_(std::move(context)) {}

void ByteReader::fail(const std::string& what) const {
  throw Error(context_ + ": " + what);
}

void ByteReader::raw(void* data, std::size_t size) {
  if (size > bytes_.size() - offset_) fail("truncated (a value runs past the end of the section)");
  std::memcpy(data, bytes_.data() + offset_, size);
  offset_ += size;
}
std::uint32_t ByteReader::u32() {
  std::uint32_t v;
  raw(&v, sizeof v);
  return v;
}
std::int32_t ByteReader::i32() {
  std::int32_t v;
  raw(&v, sizeof v);
  return v;
}
std::uint64_t ByteReader::u64() {
  std::uint64_t v;
  raw(&v, sizeof v);
  return v;
}
float ByteReader::f32() {
  float v;
  raw(&v, sizeof v);
  return v;
}
double ByteReader::f64() {
  double v;
  raw(&v, sizeof v);
  return v;
}
std::size_t ByteReader::read_count(std::size_t element_size) {
  const std::uint64_t count = u32();
  if (count * element_size > bytes_.size() - offset_) fail("truncated (a stored size exceeds the section)");
  return static_cast<std::size_t>(count);
}
std::string ByteReader::string() {
  std::string v(read_count(1), '\0');
  raw(v.data(), v.size());
  return v;
}
Eigen::MatrixXd ByteReader::matrix_f64() {
  const std::uint64_t rows = u32();
  const std::uint64_t cols = u32();
  if (rows * cols * sizeof(double) > bytes_.size() - offset_) fail("truncated (a matrix exceeds the section)");
  Eigen::MatrixXd m(rows, cols);
  raw(m.data(), sizeof(double) * m.size());
  if (!m.allFinite()) fail("corrupt (non-finite numbers in a matrix)");
  return m;
}
Eigen::MatrixXf ByteReader::matrix_f32() {
  const std::uint64_t rows = u32();
  const std::uint64_t cols = u32();
  if (rows * cols * sizeof(float) > bytes_.size() - offset_) fail("truncated (a matrix exceeds the section)");
  Eigen::MatrixXf m(rows, cols);
  raw(m.data(), sizeof(float) * m.size());
  if (!m.allFinite()) fail("corrupt (non-finite numbers in a matrix)");
  return m;
}
std::vector<int> ByteReader::vector_i32() {
  std::vector<int> v(read_count(sizeof(std::int32_t)));
  for (auto& x : v) x = i32();
  return v;
}
void ByteReader::expect_end() const {
  if (offset_ != bytes_.size())
    fail("corrupt (" + std::to_string(bytes_.size() - offset_) + " unexpected bytes at the end)");
}

// ---------------------------------------------------------------------------------------------
// Tags

SectionTag make_tag(const char (&text)[5]) {
  return {text[0], text[1], text[2], text[3]};
}
std::string tag_string(const SectionTag& tag) {
  return std::string(tag.data(), tag.size());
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
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(name + ": cannot open model file (permission denied?)");
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());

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

// ---------------------------------------------------------------------------------------------

fs::path output_file(const fs::path& path) {
  std::error_code ec;
  fs::path target = path;
  if (fs::is_symlink(fs::symlink_status(path, ec))) {
    target = fs::weakly_canonical(path, ec);  // the whole chain of links
    if (ec) throw Error(path.string() + ": cannot write (cannot follow the symbolic link)");
  }
  const fs::path folder = target.has_parent_path() ? target.parent_path() : fs::path(".");
  if (!fs::is_directory(folder, ec))
    throw Error(path.string() + (fs::exists(folder, ec)
                                     ? ": cannot write (" + folder.string() + " is a file, not a folder)"
                                     : std::string(": cannot write (folder does not exist)")));
  const fs::file_status status = fs::status(target, ec);
  if (fs::is_directory(status)) throw Error(path.string() + ": cannot write (it is a folder)");
  if (fs::exists(status) && !fs::is_regular_file(status))
    throw Error(path.string() + ": cannot write (not a regular file, e.g. a device or a pipe)");
  constexpr fs::perms kAnyWrite = fs::perms::owner_write | fs::perms::group_write | fs::perms::others_write;
  if (fs::exists(status) && (status.permissions() & kAnyWrite) == fs::perms::none)
    throw Error(path.string() + ": cannot write (the file is read-only)");
  return target;
}

void throw_file_error(const fs::path& path, std::size_t line, const std::string& what) {
  std::string message = path.string();
  if (line > 0) message += ":" + std::to_string(line);
  throw Error(message + ": " + what);
}

void require_regular_file(const fs::path& path, const std::string& what) {
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (!fs::exists(status)) throw Error(path.string() + ": " + what + " not found");
  if (fs::is_directory(status)) throw Error(path.string() + ": " + what + " is a folder, not a file");
  if (!fs::is_regular_file(status)) throw Error(path.string() + ": " + what + " is not a regular file");
}

namespace {

// Fixed storage, so that the signal handler touches no allocator: each slot holds a path as a
// C string, or is empty.
constexpr int kTemporarySlots = 16;
constexpr std::size_t kTemporaryPathMax = 4096;
char temporary_paths[kTemporarySlots][kTemporaryPathMax];
volatile std::sig_atomic_t temporary_used[kTemporarySlots];
std::mutex temporary_mutex;

extern "C" void remove_temporaries_and_reraise(int signal_number) {
  for (int i = 0; i < kTemporarySlots; ++i)
    if (temporary_used[i]) ::unlink(temporary_paths[i]);  // async-signal-safe
  std::signal(signal_number, SIG_DFL);
  std::raise(signal_number);
}

}  // namespace

void register_temporary_file(const fs::path& path) {
  const std::string text = path.string();
  if (text.size() >= kTemporaryPathMax) return;
  const std::lock_guard<std::mutex> lock(temporary_mutex);
  for (int i = 0; i < kTemporarySlots; ++i) {
    if (temporary_used[i]) continue;
    std::memcpy(temporary_paths[i], text.c_str(), text.size() + 1);
    temporary_used[i] = 1;
    return;
  }
}

void unregister_temporary_file(const fs::path& path) {
  const std::string text = path.string();
  const std::lock_guard<std::mutex> lock(temporary_mutex);
  for (int i = 0; i < kTemporarySlots; ++i)
    if (temporary_used[i] && text == temporary_paths[i]) temporary_used[i] = 0;
}

void install_interrupt_cleanup() {
  std::signal(SIGINT, remove_temporaries_and_reraise);
  std::signal(SIGTERM, remove_temporaries_and_reraise);
}

void write_file_atomically(const fs::path& path, const std::vector<std::uint8_t>& bytes) {
  const fs::path target = output_file(path);
  std::error_code ec;
  std::random_device entropy;
  fs::path temporary = target;
  temporary += ".tmp-" + std::to_string(entropy());
  register_temporary_file(temporary);
  struct Unregister {
    const fs::path& path;
    ~Unregister() { unregister_temporary_file(path); }
  } unregister{temporary};
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out) throw Error(path.string() + ": cannot write (permission denied or read-only folder)");
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) {
      out.close();
      fs::remove(temporary, ec);
      throw Error(path.string() + ": write failed (disk full?)");
    }
  }
  fs::rename(temporary, target, ec);
  if (ec) {
    fs::remove(temporary, ec);
    throw Error(path.string() + ": cannot replace file: " + ec.message());
  }
}

void write_file_atomically(const fs::path& path, const std::string& text) {
  write_file_atomically(path, std::vector<std::uint8_t>(text.begin(), text.end()));
}

}  // namespace facetrack
