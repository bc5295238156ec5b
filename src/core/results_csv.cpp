#include "facetrack/core/results_csv.hpp"

#include <cmath>

#include "facetrack/core/error.hpp"
#include "facetrack/core/file_error.hpp"
#include "facetrack/core/landmarks.hpp"

namespace fs = std::filesystem;

namespace facetrack {

namespace {

constexpr int kPoints = ibug68::kNumPoints;
constexpr int kFixedColumns = 3;  // file, success, confidence
constexpr int kColumns = kFixedColumns + 2 * kPoints;

// The name of coordinate column `index` (0-based among the 136 coordinates): x_0 ... y_67.
std::string coordinate_name(int index) {
  return (index < kPoints ? "x_" : "y_") + std::to_string(index % kPoints);
}

std::string format_row(const ImageResult& result) {
  if (result.file.find_first_of("\r\n") != std::string::npos)
    throw Error("results CSV: file name with a line break: " + in_quotes(result.file));
  if (!std::isfinite(result.confidence)) throw Error("results CSV: " + result.file + ": non-finite confidence");
  std::string row = csv_field(result.file) + (result.success ? ",1," : ",0,");
  append_general(row, result.confidence, 6);
  if (!result.success) return row + std::string(2 * kPoints, ',');

  if (result.shape.rows() != kPoints || result.shape.cols() != 2)
    throw Error("results CSV: " + result.file + ": a successful result needs 68 points, it has " +
                std::to_string(result.shape.rows()));
  if (!result.shape.allFinite()) throw Error("results CSV: " + result.file + ": non-finite landmark coordinates");
  // 4 decimals: far below any landmark error, and short enough to read.
  for (int axis = 0; axis < 2; ++axis) {
    for (int i = 0; i < kPoints; ++i) {
      row += ",";
      append_fixed(row, result.shape(i, axis), 4);
    }
  }
  return row;
}

double parse_field(const std::string& text, const std::string& column, const CsvReader& at) {
  double value = 0;
  if (!parse_number(text, value)) at.fail("column " + column + ": non-numeric value " + in_quotes(text));
  return value;
}

void parse_coordinates(const std::vector<std::string>& fields, ImageResult& result, const CsvReader& at) {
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

ImageResult parse_row(const std::vector<std::string>& fields, const CsvReader& at) {
  if (fields.size() != kColumns)
    at.fail("expected " + std::to_string(kColumns) + " columns, found " + std::to_string(fields.size()));
  ImageResult result;
  result.file = fields[0];
  if (result.file.empty()) at.fail("empty file name");
  if (fields[1] != "0" && fields[1] != "1") at.fail("column success: expected 0 or 1, got " + in_quotes(fields[1]));
  result.success = fields[1] == "1";
  result.confidence = parse_field(fields[2], "confidence", at);
  parse_coordinates(fields, result, at);
  return result;
}

std::vector<std::string> header_fields() {
  std::vector<std::string> names{"file", "success", "confidence"};
  for (int index = 0; index < 2 * kPoints; ++index) names.push_back(coordinate_name(index));
  return names;
}

}  // namespace

std::string image_results_csv_header() {
  std::string header;
  for (const std::string& name : header_fields()) header += (header.empty() ? "" : ",") + name;
  return header;
}

void write_image_results_csv(const fs::path& path, const std::vector<ImageResult>& results) {
  std::vector<std::string> rows;  // formatted (and checked) before the output is created
  rows.reserve(results.size());
  for (const ImageResult& result : results) rows.push_back(format_row(result));
  CsvWriter writer(path);
  writer.write_line(image_results_csv_header());
  for (const std::string& row : rows) writer.write_line(row);
  writer.close();
}

std::vector<ImageResult> read_image_results_csv(const fs::path& path) {
  CsvReader reader(path, "results CSV");
  std::vector<std::string> fields;
  if (!reader.next(fields)) throw Error(path.string() + ": empty file (expected the header line)");
  if (fields != header_fields())
    reader.fail("bad header: expected 'file,success,confidence,x_0,...,x_67,y_0,...,y_67'");
  std::vector<ImageResult> results;
  while (reader.next(fields)) results.push_back(parse_row(fields, reader));
  return results;
}

}  // namespace facetrack
