#pragma once
// The per-frame tracking CSV: what ft-track writes for a video and what ft-retarget reads (and
// writes back with one coefficient column per blendshape). docs/retargeting.md has the details.
//
// The header line is
//
//     frame,timestamp,success,confidence,x_0,...,x_67,y_0,...,y_67,
//     pose_Rx,pose_Ry,pose_Rz,pose_scale,pose_Tx,pose_Ty[,<coefficient name>...]
//
// (one line), and each row is one video frame:
// - frame: 0-based frame index; timestamp: seconds from the start of the video;
// - success: 1 or 0; confidence: the producer's own score (only comparable within one tool);
// - x_i, y_i: the 68 iBUG landmarks as 0-based pixel centres (the convention of Shape2D), all x
//   before all y;
// - pose: a weak-perspective head pose, image = pose_scale * (R * p)_xy + (pose_Tx, pose_Ty)
//   for a point p of the producer's 3D face in camera axes (x right, y down, z away from the
//   camera), with R = Rx(pose_Rx) * Ry(pose_Ry) * Rz(pose_Rz) (radians; pitch, yaw, roll);
// - optional trailing columns: coefficients (e.g. blendshape weights), named in the header.
// A failed frame (success 0) has empty landmark, pose and coefficient fields.
//
// The file follows the CSV rule of csv.hpp (quoting, line ends, numbers in any locale). The
// reader is lenient about what it does not need, so that a CSV from another tool works:
// columns are found by name (spaces around names and values are ignored), only x_0..y_67 are
// required, missing frame/timestamp/success/confidence/pose columns take defaults, and every
// other column is read as a coefficient column.

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "facetrack/core/csv.hpp"
#include "facetrack/core/geometry.hpp"

namespace facetrack {

struct FrameResult {
  int frame = 0;
  double timestamp = 0.0;  // seconds
  bool success = false;
  double confidence = 0.0;
  Shape2D shape;                                       // 68 x 2, 0-based pixel centres; empty unless success
  Eigen::Vector3d rotation = Eigen::Vector3d::Zero();  // pose_Rx, pose_Ry, pose_Rz (radians)
  double scale = 0.0;
  Eigen::Vector2d translation = Eigen::Vector2d::Zero();
  // One value per coefficient column of the file (NaN where a field was empty); may be empty
  // when the file has no coefficient columns.
  std::vector<double> coefficients;
};

struct TrackingCsv {
  std::vector<std::string> coefficient_names;  // the trailing columns, in file order
  std::vector<FrameResult> frames;
};

// The header line (without the line end) for the given coefficient columns.
std::string tracking_csv_header(const std::vector<std::string>& coefficient_names = {});

// Writes a tracking CSV row by row (a long video need not be held in memory) to a temporary
// file beside `path`, and renames it to `path` on close() (CsvWriter): a crash or an exception
// never leaves a truncated CSV or clobbers an existing one. Destroying an unclosed writer
// removes the temporary file.
class TrackingCsvWriter {
 public:
  // Throws Error when the folder does not exist or the file cannot be created, or when a
  // coefficient name is empty or contains a line break (other names are quoted as needed).
  TrackingCsvWriter(std::filesystem::path path, std::vector<std::string> coefficient_names = {});

  // Throws Error for a successful frame whose shape is not 68 x 2 or not finite, or whose
  // coefficient count differs from the header's, and for a timestamp that is not finite and
  // >= 0 (a failed frame's shape and coefficients are not written). A non-finite confidence,
  // pose value or coefficient is written as an empty field.
  void write(const FrameResult& frame);
  // Flushes and renames onto the final name. Throws Error when writing failed (disk full).
  void close();
  const std::filesystem::path& path() const { return writer_.path(); }

 private:
  CsvWriter writer_;
  std::size_t num_coefficients_ = 0;
};

// Writes all frames at once (through TrackingCsvWriter).
void write_tracking_csv(const std::filesystem::path& path, const TrackingCsv& csv);

// Reads a tracking CSV (blank lines skipped, any line end). Throws Error naming "file:line" and
// the problem: no header or no x_0..y_67 columns, a duplicated column, a wrong field count, a
// non-numeric value, a negative timestamp, a success value other than 0/1, missing landmarks on
// a success row, a landmark beyond a million pixels.
TrackingCsv read_tracking_csv(const std::filesystem::path& path);

}  // namespace facetrack
