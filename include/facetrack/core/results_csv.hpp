#pragma once
// Per-image landmark results as a CSV file: what a detector or fitter found on each image of a
// set, in one format that every tool (ours and the peers' wrappers) writes and ft-eval reads.
//
// The header line is exactly
//
//     file,success,confidence,x_0,...,x_67,y_0,...,y_67
//
// and each row holds one image: its path as given to the tool, 1 or 0, the tool's confidence,
// then the 68 x and the 68 y coordinates as 0-based pixel centres (the convention of Shape2D).
// All x before all y, so that a spreadsheet shows one coordinate per column group. A failed
// image (success 0) has empty coordinate fields: "img.jpg,0,0,,,...". Quoting, line ends and
// numbers follow the CSV rule of csv.hpp: a file name containing a comma or a quote is quoted
// ("a,b.jpg", "say ""cheese"".jpg").

#include <filesystem>
#include <string>
#include <vector>

#include "facetrack/core/csv.hpp"
#include "facetrack/core/geometry.hpp"

namespace facetrack {

struct ImageResult {
  std::string file;  // the image path as given (ft-eval matches its stem to NAME.pts)
  bool success = false;
  double confidence = 0.0;  // the tool's own score; only comparable within one tool
  Shape2D shape;            // 68 x 2, 0-based pixel centres; empty unless success
};

// The header line, without the line end.
std::string image_results_csv_header();

// Writes the results through write_file_atomically, so a failure never leaves half a file.
// Throws Error for a successful result whose shape is not 68 x 2 or not finite, and for a file
// name with a line break (which no line-based reader could take back).
void write_image_results_csv(const std::filesystem::path& path, const std::vector<ImageResult>& results);

// Reads a file written by write_image_results_csv (blank lines are skipped, any line end). Throws Error naming
// "file:line" and the problem: a missing or different header, a wrong column count, a success value other than 0/1, a
// non-numeric value, an empty coordinate on a success row or a coordinate on a failure row, an unterminated quote.
std::vector<ImageResult> read_image_results_csv(const std::filesystem::path& path);

// csv_field() (csv.hpp) quotes a file name for other CSV files that name images, e.g. ft-eval's
// per-image report.

}  // namespace facetrack
