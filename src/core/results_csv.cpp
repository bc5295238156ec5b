#include "facetrack/core/results_csv.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "facetrack/core/error.hpp"
#include "facetrack/core/landmarks.hpp"
#include "facetrack/core/model_file.hpp"

namespace fs = std::filesystem;

namespace facetrack {

namespace {

constexpr int kPoints = ibug68::kNumPoints;
constexpr int kFixedColumns = 3;  // file, success, confidence
constexpr int kColumns = kFixedColumns + 2 * kPoints;

// Where a reading error is: "results.csv:12".
struct Location {
  const fs::path& path;
  int line;

  [[noreturn]] void fail(const std::string& what) const {
    throw Error(path.string() + ":" + std::to_string(line) + ": " + what);
  }
};

// The name of coordinate column `index` (0-based among the 136 coordinates): x_0 ... y_67.
std::string coordinate_name(int index) {
  return (index < kPoints ? "x_" : "y_") + std::to_string(index % kPoints);
}

std::string format_number(double value, const char* format) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, format, value);
  return buffer;
}

std::string format_row(const ImageResult& result) {
  if (result.file.find_first_of("\r\n") != std::string::npos)
    throw Error("results CSV: file name with a line break: '" + result.file + "'");
  std::string row =
      csv_field(result.file) + (result.success ? ",1," : ",0,") + format_number(result.confidence, "%.6g");
  if (!result.success) return row + std::string(2 * kPoints, ',');

  if (result.shape.rows() != kPoints || result.shape.cols() != 2)
    throw Error("results CSV: " + result.file + ": a successful result needs 68 points, it has " +
                std::to_string(result.shape.rows()));
  if (!result.shape.allFinite()) throw Error("results CSV: " + result.file + ": non-finite landmark coordinates");
  // 4 decimals: far below any landmark error, and short enough to read.
  for (int axis = 0; axis < 2; ++axis)
    for (int i = 0; i < kPoints; ++i) row += "," + format_number(result.shape(i, axis), "%.4f");
  return row;
}

// Reads the quoted field whose opening quote is line[i], and moves i past its closing quote.
std::string quoted_field(const std::string& line, std::size_t& i, const Location& at) {
  std::string field;
  for (++i;; ++i) {
    if (i >= line.size()) at.fail("unterminated quoted field");
    if (line[i] != '"') {
      field += line[i];
    } else if (i + 1 < line.size() && line[i + 1] == '"') {
      field += '"';  // a doubled quote stands for one
      ++i;
    } else {
      ++i;
      return field;
    }
  }
}

// Splits one line into its fields (RFC 4180 quoting, no line breaks inside quotes).
std::vector<std::string> split_fields(const std::string& line, const Location& at) {
  std::vector<std::string> fields;
  std::size_t i = 0;
  while (true) {
    if (i < line.size() && line[i] == '"') {
      fields.push_back(quoted_field(line, i, at));
      if (i < line.size() && line[i] != ',')
        at.fail("text after the closing quote of field " + std::to_string(fields.size()));
    } else {
      const std::size_t end = std::min(line.find(',', i), line.size());
      fields.push_back(line.substr(i, end - i));
      i = end;
    }
    if (i >= line.size()) return fields;
    ++i;  // the comma
  }
}

bool parse_double(const std::string& text, double& value) {
  const char* end = text.data() + text.size();
  const auto [stop, error] = std::from_chars(text.data(), end, value);
  return error == std::errc() && stop == end && std::isfinite(value);
}

double parse_field(const std::string& text, const std::string& column, const Location& at) {
  double value = 0;
  if (!parse_double(text, value)) at.fail("column " + column + ": non-numeric value '" + text + "'");
  return value;
}

void parse_coordinates(const std::vector<std::string>& fields, ImageResult& result, const Location& at) {
  if (result.success) result.shape.resize(kPoints, 2);
  for (int index = 0; index < 2 * kPoints; ++index) {
    const std::string& text = fields[kFixedColumns + index];
    if (!result.success) {
      if (!text.empty()) at.fail("column " + coordinate_name(index) + ": a failure row (success 0) has coordinates");
      continue;
    }
    if (text.empty()) at.fail("column " + coordinate_name(index) + ": empty coordinate on a success row");
    result.shape(index % kPoints, index / kPoints) = parse_field(text, coordinate_name(index), at);
  }
}

ImageResult parse_row(const std::string& line, const Location& at) {
  const std::vector<std::string> fields = split_fields(line, at);
  if (fields.size() != kColumns)
    at.fail("expected " + std::to_string(kColumns) + " columns, found " + std::to_string(fields.size()));
  ImageResult result;
  result.file = fields[0];
  if (result.file.empty()) at.fail("empty file name");
  if (fields[1] != "0" && fields[1] != "1") at.fail("column success: expected 0 or 1, got '" + fields[1] + "'");
  result.success = fields[1] == "1";
  result.confidence = parse_field(fields[2], "confidence", at);
  parse_coordinates(fields, result, at);
  return result;
}

void strip_line_end(std::string& line) {
  if (!line.empty() && line.back() == '\r') line.pop_back();
}

}  // namespace

std::string image_results_csv_header() {
  std::string header = "file,success,confidence";
  for (int index = 0; index < 2 * kPoints; ++index) header += "," + coordinate_name(index);
  return header;
}

std::string csv_field(const std::string& text) {
  if (text.find_first_of(",\"") == std::string::npos) return text;
  std::string quoted = "\"";
  for (char c : text) quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
  return quoted + "\"";
}

void write_image_results_csv(const fs::path& path, const std::vector<ImageResult>& results) {
  std::string text = image_results_csv_header() + "\n";
  for (const ImageResult& result : results) text += format_row(result) + "\n";
  write_file_atomically(path, text);
}

std::vector<ImageResult> read_image_results_csv(const fs::path& path) {
  require_regular_file(path, "results CSV");
  std::ifstream in(path);
  if (!in) throw Error(path.string() + ": cannot open results CSV");
  std::string line;
  if (!std::getline(in, line)) throw Error(path.string() + ": empty file (expected the header line)");
  strip_line_end(line);
  if (line != image_results_csv_header())
    Location{path, 1}.fail("bad header: expected 'file,success,confidence,x_0,...,x_67,y_0,...,y_67'");

  std::vector<ImageResult> results;
  for (int number = 2; std::getline(in, line); ++number) {
    strip_line_end(line);
    if (line.empty()) continue;
    results.push_back(parse_row(line, Location{path, number}));
  }
  return results;
}

}  // namespace facetrack
