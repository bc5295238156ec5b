#pragma once
// Little-endian binary values in a byte buffer: what every model file section is made of
// (docs/model-format.md). ByteWriter appends; ByteReader reads back, checking every read and
// every stored size against the end, so a corrupt or hostile file is an Error, never a read
// past the buffer or a huge allocation.

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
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

// The longest side a stored matrix may have (the shipped models' longest is 2,141): a corrupt
// size past it is refused as truncated, even for a matrix with no elements.
constexpr std::uint64_t kMaxMatrixSide = std::uint64_t{1} << 24;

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
  bool fits(std::uint64_t rows, std::uint64_t cols, std::size_t element_size) const;
  const std::vector<std::uint8_t>& bytes_;
  std::size_t offset_ = 0;
  std::string context_;
};

}  // namespace facetrack
