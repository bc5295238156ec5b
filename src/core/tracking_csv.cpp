#include "facetrack/core/tracking_csv.hpp"

#include <array>
#include <cmath>
#include <limits>
#include <map>

#include "facetrack/core/error.hpp"
#include "facetrack/core/file_error.hpp"

namespace fs = std::filesystem;

namespace facetrack {

namespace {

constexpr int kPoints = 68;
constexpr int kPoseValues = 6;
// No camera has a million pixels on a side: beyond that a landmark is a broken file.
constexpr double kMaxPixelCoordinate = 1e6;
const char* const kPoseColumns[kPoseValues] = {"pose_Rx", "pose_Ry", "pose_Rz", "pose_scale", "pose_Tx", "pose_Ty"};

std::string coordinate_column(int axis, int point) {
  return std::string(1, axis == 0 ? 'x' : 'y') + "_" + std::to_string(point);
}

// An optional number: empty when it is not finite (the reader takes an empty field as absent).
void append_optional(std::string& row, double value, bool fixed, int precision) {
  row += ",";
  if (!std::isfinite(value)) return;
  if (fixed)
    append_fixed(row, value, precision);
  else
    append_general(row, value, precision);
}

// The landmarks, pose and coefficients of a successful frame, each after a comma.
void append_success_fields(std::string& row, const FrameResult& frame) {
  for (int axis = 0; axis < 2; ++axis) {
    for (int i = 0; i < kPoints; ++i) {
      row += ",";
      append_fixed(row, frame.shape(i, axis), 3);
    }
  }
  for (int k = 0; k < 3; ++k) append_optional(row, frame.rotation(k), true, 6);
  append_optional(row, frame.scale, false, 8);
  for (int k = 0; k < 2; ++k) append_optional(row, frame.translation(k), true, 3);
  for (double c : frame.coefficients) append_optional(row, c, true, 6);
}

// Where a file's columns are: the 136 coordinates, the optional known columns (-1 when absent)
// and the coefficient columns (every other one).
struct Columns {
  std::vector<std::string> names;
  std::array<std::size_t, 2 * kPoints> xy{};
  long frame = -1, timestamp = -1, success = -1, confidence = -1;
  std::array<long, kPoseValues> pose{};
  std::vector<std::size_t> coefficients;
};

Columns find_columns(std::vector<std::string> header, const CsvReader& at) {
  Columns columns;
  columns.names = std::move(header);
  std::map<std::string, std::size_t> index;
  for (std::size_t c = 0; c < columns.names.size(); ++c) {
    if (columns.names[c].empty()) at.fail("empty column name in the header (column " + std::to_string(c + 1) + ")");
    if (!index.emplace(columns.names[c], c).second) at.fail("column " + in_quotes(columns.names[c]) + " appears twice");
  }
  std::vector<bool> known(columns.names.size(), false);
  const auto find = [&](const std::string& name) -> long {
    const auto it = index.find(name);
    if (it == index.end()) return -1;
    known[it->second] = true;
    return static_cast<long>(it->second);
  };
  for (int axis = 0; axis < 2; ++axis) {
    for (int i = 0; i < kPoints; ++i) {
      const long c = find(coordinate_column(axis, i));
      if (c < 0)
        at.fail("not a tracking CSV: no column " + coordinate_column(axis, i) + " (68 landmarks x_0..x_67, y_0..y_67)");
      columns.xy[axis * kPoints + i] = static_cast<std::size_t>(c);
    }
  }
  columns.frame = find("frame");
  columns.timestamp = find("timestamp");
  columns.success = find("success");
  columns.confidence = find("confidence");
  for (int k = 0; k < kPoseValues; ++k) columns.pose[k] = find(kPoseColumns[k]);
  find("face_id");  // OpenFace-style CSVs carry one; it is not a coefficient
  for (std::size_t c = 0; c < columns.names.size(); ++c)
    if (!known[c]) columns.coefficients.push_back(c);
  return columns;
}

// The fields of one row, read by column.
class RowReader {
 public:
  RowReader(const std::vector<std::string>& fields, const Columns& columns, const CsvReader& at)
      : fields_(fields), columns_(columns), at_(at) {}

  // False for an empty field (or an absent column); throws for a field that is not a number.
  bool number(long column, double& value) const {
    if (column < 0 || field(column).empty()) return false;
    if (!parse_number(field(column), value)) fail(column, in_quotes(field(column)) + " is not a number");
    return true;
  }
  const std::string& field(long column) const { return fields_[static_cast<std::size_t>(column)]; }
  [[noreturn]] void fail(long column, const std::string& what) const {
    at_.fail("column " + printable(columns_.names[static_cast<std::size_t>(column)], 40) + ": " + what);
  }

 private:
  const std::vector<std::string>& fields_;
  const Columns& columns_;
  const CsvReader& at_;
};

void read_frame_fields(const RowReader& row, const Columns& columns, FrameResult& frame) {
  double value = 0.0;
  if (row.number(columns.frame, value)) {
    if (value != std::floor(value) || value < 0 || value > std::numeric_limits<int>::max())
      row.fail(columns.frame, in_quotes(row.field(columns.frame)) + " is not a frame index");
    frame.frame = static_cast<int>(value);
  }
  if (row.number(columns.timestamp, frame.timestamp) && frame.timestamp < 0)
    row.fail(columns.timestamp, in_quotes(row.field(columns.timestamp)) + " is negative");
  frame.confidence = 1.0;
  if (columns.confidence >= 0) {
    frame.confidence = 0.0;
    row.number(columns.confidence, frame.confidence);
  }
  if (columns.success >= 0) {
    const std::string& success = row.field(columns.success);
    if (success != "0" && success != "1") row.fail(columns.success, in_quotes(success) + " is not 0 or 1");
    frame.success = success == "1";
  } else {
    frame.success = !row.field(static_cast<long>(columns.xy[0])).empty();
  }
}

void read_landmarks_and_pose(const RowReader& row, const Columns& columns, FrameResult& frame) {
  frame.shape.resize(kPoints, 2);
  for (int axis = 0; axis < 2; ++axis) {
    for (int i = 0; i < kPoints; ++i) {
      const long c = static_cast<long>(columns.xy[axis * kPoints + i]);
      if (!row.number(c, frame.shape(i, axis))) row.fail(c, "empty on a success row");
      if (!(std::abs(frame.shape(i, axis)) < kMaxPixelCoordinate))
        row.fail(c, in_quotes(row.field(c)) + " is not a pixel coordinate");
    }
  }
  double pose[kPoseValues] = {0, 0, 0, 0, 0, 0};
  for (int k = 0; k < kPoseValues; ++k) row.number(columns.pose[k], pose[k]);
  frame.rotation = Eigen::Vector3d(pose[0], pose[1], pose[2]);
  frame.scale = pose[3];
  frame.translation = Eigen::Vector2d(pose[4], pose[5]);
}

FrameResult read_frame(const std::vector<std::string>& fields, const Columns& columns, int row_index,
                       const CsvReader& at) {
  if (fields.size() != columns.names.size())
    at.fail(std::to_string(fields.size()) + " fields, the header has " + std::to_string(columns.names.size()));
  const RowReader row(fields, columns, at);
  FrameResult frame;
  frame.frame = row_index;
  read_frame_fields(row, columns, frame);
  if (frame.success) read_landmarks_and_pose(row, columns, frame);
  frame.coefficients.resize(columns.coefficients.size(), std::numeric_limits<double>::quiet_NaN());
  for (std::size_t k = 0; k < columns.coefficients.size(); ++k)
    row.number(static_cast<long>(columns.coefficients[k]), frame.coefficients[k]);
  return frame;
}

}  // namespace

std::string tracking_csv_header(const std::vector<std::string>& coefficient_names) {
  std::string header = "frame,timestamp,success,confidence";
  for (int axis = 0; axis < 2; ++axis)
    for (int i = 0; i < kPoints; ++i) header += "," + coordinate_column(axis, i);
  for (const char* name : kPoseColumns) header += std::string(",") + name;
  for (const auto& name : coefficient_names) header += "," + csv_field(name);
  return header;
}

// -------------------------------------------------------------------------------------------
// Writer

namespace {

void check_coefficient_name(const std::string& name) {
  if (name.find_first_not_of(" \t") == std::string::npos) throw Error("tracking CSV: empty coefficient column name");
  if (name.find_first_of("\r\n") != std::string::npos)
    throw Error("tracking CSV: coefficient column name " + in_quotes(name) + " contains a line break");
}

// Checks the names before the output is created: a bad name leaves no file behind.
fs::path checked(fs::path path, const std::vector<std::string>& coefficient_names) {
  for (const auto& name : coefficient_names) check_coefficient_name(name);
  return path;
}

}  // namespace

TrackingCsvWriter::TrackingCsvWriter(fs::path path, std::vector<std::string> coefficient_names)
    : writer_(checked(std::move(path), coefficient_names)), num_coefficients_(coefficient_names.size()) {
  writer_.write_line(tracking_csv_header(coefficient_names));
}

void TrackingCsvWriter::write(const FrameResult& frame) {
  const std::string where = path().string() + ": frame " + std::to_string(frame.frame) + ": ";
  if (!(std::isfinite(frame.timestamp) && frame.timestamp >= 0))
    throw Error(where + "the timestamp must be finite and >= 0");
  std::string row = std::to_string(frame.frame) + ",";
  append_fixed(row, frame.timestamp, 6);
  row += frame.success ? ",1" : ",0";
  append_optional(row, frame.confidence, false, 6);
  if (frame.success) {
    if (frame.shape.rows() != kPoints || frame.shape.cols() != 2 || !frame.shape.allFinite())
      throw Error(where + "a successful frame needs 68 finite landmarks");
    if (frame.coefficients.size() != num_coefficients_)
      throw Error(where + std::to_string(frame.coefficients.size()) + " coefficients for " +
                  std::to_string(num_coefficients_) + " coefficient columns");
    append_success_fields(row, frame);
  } else {
    // A failed frame has no landmarks, pose or coefficients: empty fields keep the columns.
    row.append(2 * kPoints + kPoseValues + num_coefficients_, ',');
  }
  writer_.write_line(row);
}

void TrackingCsvWriter::close() {
  writer_.close();
}

void write_tracking_csv(const fs::path& path, const TrackingCsv& csv) {
  TrackingCsvWriter writer(path, csv.coefficient_names);
  for (const auto& frame : csv.frames) writer.write(frame);
  writer.close();
}

// -------------------------------------------------------------------------------------------
// Reader

TrackingCsv read_tracking_csv(const fs::path& path) {
  CsvReader reader(path, "tracking CSV");
  std::vector<std::string> fields;
  if (!reader.next(fields)) throw_file_error(path, 0, "empty file (no header line)");
  const Columns columns = find_columns(std::move(fields), reader);

  TrackingCsv csv;
  for (const std::size_t c : columns.coefficients) csv.coefficient_names.push_back(columns.names[c]);
  for (int row_index = 0; reader.next(fields); ++row_index)
    csv.frames.push_back(read_frame(fields, columns, row_index, reader));
  return csv;
}

}  // namespace facetrack
