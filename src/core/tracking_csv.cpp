#include "facetrack/core/tracking_csv.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <random>
#include <sstream>

#include "facetrack/core/error.hpp"
#include "facetrack/core/model_file.hpp"

namespace fs = std::filesystem;

namespace facetrack {

namespace {

constexpr int kPoints = 68;
// No camera has a million pixels on a side: beyond that a landmark is a broken file.
constexpr double kMaxPixelCoordinate = 1e6;
const char* const kPoseColumns[6] = {"pose_Rx", "pose_Ry", "pose_Rz", "pose_scale", "pose_Tx", "pose_Ty"};

std::string trim(const std::string& text) {
  const auto first = text.find_first_not_of(" \t\r");
  if (first == std::string::npos) return {};
  const auto last = text.find_last_not_of(" \t\r");
  return text.substr(first, last - first + 1);
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> fields;
  std::size_t start = 0;
  for (;;) {
    const auto comma = line.find(',', start);
    fields.push_back(trim(line.substr(start, comma == std::string::npos ? std::string::npos : comma - start)));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return fields;
}

bool parse_number(const std::string& text, double& value) {
  if (text.empty()) return false;
  const char* begin = text.data();
  if (*begin == '+') ++begin;
  const auto [end, ec] = std::from_chars(begin, text.data() + text.size(), value);
  return ec == std::errc() && end == text.data() + text.size() && std::isfinite(value);
}

// "%.*f" without the locale dependence of printf: from_chars/to_chars are locale-independent.
void append_fixed(std::string& out, double value, int precision) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::fixed, precision);
  out.append(buffer, result.ptr);
}
void append_general(std::string& out, double value, int precision) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::general, precision);
  out.append(buffer, result.ptr);
}

void check_name(const std::string& name) {
  if (trim(name).empty()) throw Error("tracking CSV: empty coefficient column name");
  if (name.find_first_of(",\"\r\n") != std::string::npos)
    throw Error("tracking CSV: coefficient column name '" + name + "' contains a comma, quote or line break");
}

}  // namespace

std::string tracking_csv_header(const std::vector<std::string>& coefficient_names) {
  std::string header = "frame,timestamp,success,confidence";
  for (const char axis : {'x', 'y'})
    for (int i = 0; i < kPoints; ++i) header += std::string(",") + axis + "_" + std::to_string(i);
  for (const char* name : kPoseColumns) header += std::string(",") + name;
  for (const auto& name : coefficient_names) header += "," + name;
  return header;
}

// -------------------------------------------------------------------------------------------
// Writer

TrackingCsvWriter::TrackingCsvWriter(fs::path path, std::vector<std::string> coefficient_names)
    : path_(std::move(path)), num_coefficients_(coefficient_names.size()) {
  for (const auto& name : coefficient_names) check_name(name);
  target_ = output_file(path_);
  std::random_device entropy;
  temporary_ = target_;
  temporary_ += ".tmp-" + std::to_string(entropy());
  file_ = std::fopen(temporary_.c_str(), "wb");
  if (!file_) throw Error(path_.string() + ": cannot write (permission denied or read-only folder)");
  register_temporary_file(temporary_);
  const std::string header = tracking_csv_header(coefficient_names) + "\n";
  std::fwrite(header.data(), 1, header.size(), file_);
}

TrackingCsvWriter::~TrackingCsvWriter() {
  if (file_) {
    std::fclose(file_);
    std::error_code ec;
    fs::remove(temporary_, ec);
  }
  unregister_temporary_file(temporary_);
}

void TrackingCsvWriter::write(const FrameResult& frame) {
  if (!file_) throw Error(path_.string() + ": write after close");
  std::string row = std::to_string(frame.frame) + ",";
  append_fixed(row, frame.timestamp, 6);
  row += frame.success ? ",1," : ",0,";
  append_general(row, frame.confidence, 6);
  if (frame.success) {
    if (frame.shape.rows() != kPoints || !frame.shape.allFinite())
      throw Error(path_.string() + ": frame " + std::to_string(frame.frame) +
                  ": a successful frame needs 68 finite landmarks");
    if (frame.coefficients.size() != num_coefficients_)
      throw Error(path_.string() + ": frame " + std::to_string(frame.frame) + ": " +
                  std::to_string(frame.coefficients.size()) + " coefficients for " + std::to_string(num_coefficients_) +
                  " coefficient columns");
    for (int axis = 0; axis < 2; ++axis) {
      for (int i = 0; i < kPoints; ++i) {
        row += ",";
        append_fixed(row, frame.shape(i, axis), 3);
      }
    }
    for (int k = 0; k < 3; ++k) {
      row += ",";
      append_fixed(row, frame.rotation(k), 6);
    }
    row += ",";
    append_general(row, frame.scale, 8);
    for (int k = 0; k < 2; ++k) {
      row += ",";
      append_fixed(row, frame.translation(k), 3);
    }
    for (double c : frame.coefficients) {
      row += ",";
      if (std::isfinite(c)) append_fixed(row, c, 6);
    }
  } else {
    // A failed frame has no landmarks, pose or coefficients: empty fields keep the columns.
    row.append(2 * kPoints + 6 + num_coefficients_, ',');
  }
  row += "\n";
  std::fwrite(row.data(), 1, row.size(), file_);
}

void TrackingCsvWriter::close() {
  if (!file_) return;
  const bool ok = std::fflush(file_) == 0 && !std::ferror(file_);
  const bool closed = std::fclose(file_) == 0;
  file_ = nullptr;
  std::error_code ec;
  if (!ok || !closed) {
    fs::remove(temporary_, ec);
    throw Error(path_.string() + ": write failed (disk full?)");
  }
  fs::rename(temporary_, target_, ec);
  if (ec) {
    fs::remove(temporary_, ec);
    throw Error(path_.string() + ": cannot replace file: " + ec.message());
  }
}

void write_tracking_csv(const fs::path& path, const TrackingCsv& csv) {
  TrackingCsvWriter writer(path, csv.coefficient_names);
  for (const auto& frame : csv.frames) writer.write(frame);
  writer.close();
}

// -------------------------------------------------------------------------------------------
// Reader

TrackingCsv read_tracking_csv(const fs::path& path) {
  require_regular_file(path, "tracking CSV");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw_file_error(path, 0, "cannot open tracking CSV");

  std::string line;
  std::size_t line_number = 0;
  std::vector<std::string> header;
  while (std::getline(in, line)) {
    ++line_number;
    if (!trim(line).empty()) {
      header = split(line);
      break;
    }
  }
  if (header.empty()) throw_file_error(path, 0, "empty file (no header line)");
  const std::size_t header_line = line_number;

  std::map<std::string, std::size_t> column;
  for (std::size_t c = 0; c < header.size(); ++c) {
    if (header[c].empty())
      throw_file_error(path, header_line, "empty column name in the header (column " + std::to_string(c + 1) + ")");
    if (!column.emplace(header[c], c).second)
      throw_file_error(path, header_line, "column '" + header[c] + "' appears twice");
  }
  auto find = [&](const std::string& name) -> long {
    const auto it = column.find(name);
    return it == column.end() ? -1 : static_cast<long>(it->second);
  };
  std::vector<std::size_t> xy(2 * kPoints);
  std::vector<bool> known(header.size(), false);
  for (int axis = 0; axis < 2; ++axis) {
    for (int i = 0; i < kPoints; ++i) {
      const std::string name = std::string(1, axis == 0 ? 'x' : 'y') + "_" + std::to_string(i);
      const long c = find(name);
      if (c < 0)
        throw_file_error(path, header_line,
                         "not a tracking CSV: no column " + name + " (68 landmarks x_0..x_67, y_0..y_67)");
      xy[axis * kPoints + i] = static_cast<std::size_t>(c);
      known[static_cast<std::size_t>(c)] = true;
    }
  }
  const long frame_col = find("frame"), time_col = find("timestamp"), success_col = find("success"),
             confidence_col = find("confidence");
  long pose_col[6];
  for (int k = 0; k < 6; ++k) pose_col[k] = find(kPoseColumns[k]);
  for (long c : {frame_col, time_col, success_col, confidence_col}) {
    if (c >= 0) known[static_cast<std::size_t>(c)] = true;
  }
  for (long c : pose_col) {
    if (c >= 0) known[static_cast<std::size_t>(c)] = true;
  }
  // OpenFace-style CSVs also carry a face_id; it is not a coefficient.
  if (find("face_id") >= 0) known[static_cast<std::size_t>(find("face_id"))] = true;

  TrackingCsv csv;
  std::vector<std::size_t> coefficient_cols;
  for (std::size_t c = 0; c < header.size(); ++c) {
    if (!known[c]) {
      csv.coefficient_names.push_back(header[c]);
      coefficient_cols.push_back(c);
    }
  }

  int row_index = 0;
  while (std::getline(in, line)) {
    ++line_number;
    if (trim(line).empty()) continue;
    const std::vector<std::string> fields = split(line);
    if (fields.size() != header.size())
      throw_file_error(path, line_number,
                       std::to_string(fields.size()) + " fields, the header has " + std::to_string(header.size()));
    auto number = [&](std::size_t c, double& value) {
      if (fields[c].empty()) return false;
      if (!parse_number(fields[c], value))
        throw_file_error(path, line_number, "column " + header[c] + ": '" + fields[c] + "' is not a number");
      return true;
    };
    FrameResult frame;
    double value = 0.0;
    frame.frame = row_index;
    if (frame_col >= 0 && number(static_cast<std::size_t>(frame_col), value)) {
      if (value != std::floor(value) || value < 0 || value > std::numeric_limits<int>::max())
        throw_file_error(path, line_number,
                         "column frame: '" + fields[static_cast<std::size_t>(frame_col)] + "' is not a frame index");
      frame.frame = static_cast<int>(value);
    }
    if (time_col >= 0 && number(static_cast<std::size_t>(time_col), frame.timestamp) && frame.timestamp < 0)
      throw_file_error(path, line_number,
                       "column timestamp: '" + fields[static_cast<std::size_t>(time_col)] + "' is negative");
    if (confidence_col >= 0)
      number(static_cast<std::size_t>(confidence_col), frame.confidence);
    else
      frame.confidence = 1.0;

    const bool has_landmarks = !fields[xy[0]].empty();
    if (success_col >= 0) {
      const std::string& s = fields[static_cast<std::size_t>(success_col)];
      if (s != "0" && s != "1") throw_file_error(path, line_number, "column success: '" + s + "' is not 0 or 1");
      frame.success = s == "1";
    } else {
      frame.success = has_landmarks;
    }
    if (frame.success) {
      frame.shape.resize(kPoints, 2);
      for (int axis = 0; axis < 2; ++axis) {
        for (int i = 0; i < kPoints; ++i) {
          const std::size_t c = xy[axis * kPoints + i];
          if (!number(c, frame.shape(i, axis)))
            throw_file_error(path, line_number, "column " + header[c] + ": empty on a success row");
          if (!(std::abs(frame.shape(i, axis)) < kMaxPixelCoordinate))
            throw_file_error(path, line_number,
                             "column " + header[c] + ": '" + fields[c] + "' is not a pixel coordinate");
        }
      }
      double pose[6] = {0, 0, 0, 0, 0, 0};
      for (int k = 0; k < 6; ++k) {
        if (pose_col[k] >= 0) number(static_cast<std::size_t>(pose_col[k]), pose[k]);
      }
      frame.rotation = Eigen::Vector3d(pose[0], pose[1], pose[2]);
      frame.scale = pose[3];
      frame.translation = Eigen::Vector2d(pose[4], pose[5]);
    }
    frame.coefficients.resize(coefficient_cols.size(), std::numeric_limits<double>::quiet_NaN());
    for (std::size_t k = 0; k < coefficient_cols.size(); ++k) number(coefficient_cols[k], frame.coefficients[k]);
    csv.frames.push_back(std::move(frame));
    ++row_index;
  }
  return csv;
}

}  // namespace facetrack
