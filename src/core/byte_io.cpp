#include "facetrack/core/byte_io.hpp"

#include <cstring>

#include "facetrack/core/error.hpp"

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
  if (size == 0) return;  // an empty matrix has no data() to copy to (memcpy's null is undefined)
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
// Whether a rows x cols matrix of `element_size` bytes fits in the bytes left (without the
// product overflowing: two u32 sizes times 8 can pass 2^64), and neither side is past
// kMaxMatrixSide (an empty 0 x 4e9 matrix takes no bytes, but its loops would run for minutes).
bool ByteReader::fits(std::uint64_t rows, std::uint64_t cols, std::size_t element_size) const {
  if (rows > kMaxMatrixSide || cols > kMaxMatrixSide) return false;
  const std::uint64_t elements_left = (bytes_.size() - offset_) / element_size;
  return rows == 0 || cols <= elements_left / rows;
}

Eigen::MatrixXd ByteReader::matrix_f64() {
  const std::uint64_t rows = u32();
  const std::uint64_t cols = u32();
  if (!fits(rows, cols, sizeof(double))) fail("truncated (a matrix exceeds the section)");
  Eigen::MatrixXd m(rows, cols);
  raw(m.data(), sizeof(double) * m.size());
  if (!m.allFinite()) fail("corrupt (non-finite numbers in a matrix)");
  return m;
}
Eigen::MatrixXf ByteReader::matrix_f32() {
  const std::uint64_t rows = u32();
  const std::uint64_t cols = u32();
  if (!fits(rows, cols, sizeof(float))) fail("truncated (a matrix exceeds the section)");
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

}  // namespace facetrack
