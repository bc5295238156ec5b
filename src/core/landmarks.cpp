#include "facetrack/core/landmarks.hpp"

#include <cmath>
#include <fstream>
#include <iomanip>
#include <opencv2/core.hpp>
#include <sstream>

#include "facetrack/core/check.hpp"
#include "facetrack/core/error.hpp"
#include "facetrack/core/file_error.hpp"
#include "facetrack/core/input_file.hpp"
#include "facetrack/core/output_file.hpp"

namespace facetrack {

namespace ibug68 {

const std::array<int, kNumPoints>& mirror_index() {
  static const std::array<int, kNumPoints> index = [] {
    std::array<int, kNumPoints> m{};
    for (int i = 0; i < kNumPoints; ++i) m[i] = i;
    auto swap_pair = [&m](int i, int j) {
      m[i] = j;
      m[j] = i;
    };
    for (int i = 0; i < 8; ++i) swap_pair(i, 16 - i);       // jaw, 8 is the chin
    for (int i = 0; i < 5; ++i) swap_pair(17 + i, 26 - i);  // brows
    swap_pair(31, 35);                                      // nose wings; 27-30, 33 stay
    swap_pair(32, 34);
    const int eye_pairs[6][2] = {{36, 45}, {37, 44}, {38, 43}, {39, 42}, {40, 47}, {41, 46}};
    for (const auto& p : eye_pairs) swap_pair(p[0], p[1]);
    const int lip_pairs[7][2] = {{48, 54}, {49, 53}, {50, 52}, {55, 59}, {56, 58},  // outer
                                 {60, 64}, {61, 63}};                               // inner
    for (const auto& p : lip_pairs) swap_pair(p[0], p[1]);
    swap_pair(65, 67);  // 51, 57, 62, 66 stay
    return m;
  }();
  return index;
}

double inter_ocular_distance(const Shape2D& shape) {
  FACETRACK_CHECK(shape.rows() == kNumPoints);
  return (shape.row(kRightEyeOuter) - shape.row(kLeftEyeOuter)).norm();
}

}  // namespace ibug68

namespace {

// A line quoted in a message: at most 40 characters, anything unprintable as '?' (a binary file
// given as a .pts must not put control characters on the terminal).
std::string quoted_line(const std::string& line) {
  std::string out = line.substr(0, 40);
  for (char& c : out)
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f) c = '?';
  return "'" + out + (line.size() > 40 ? "...'" : "'");
}

bool parse_double(const std::string& token, double& value) {
  if (token.find_first_of("xX") != std::string::npos) return false;  // std::stod would read hex
  try {
    std::size_t used = 0;
    value = std::stod(token, &used);
    return used == token.size() && std::isfinite(value);
  } catch (const std::exception&) {
    return false;
  }
}

}  // namespace

Shape2D read_pts(const std::filesystem::path& path, int expected_points) {
  require_regular_file(path, "landmark file");
  std::ifstream in(path);
  if (!in) throw_file_error(path, 0, "cannot open landmark file");

  std::vector<Eigen::Vector2d> points;
  int declared_points = -1;
  bool in_braces = false;
  bool saw_close = false;
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream tokens(line);
    std::string first;
    if (!(tokens >> first)) continue;  // blank line
    if (saw_close) throw_file_error(path, line_number, "unexpected text after the closing '}'");
    if (first == "version:") continue;
    if (first == "n_points:") {
      std::string count;
      double value = 0;
      if (!(tokens >> count) || !parse_double(count, value) || value < 0 || value != int(value))
        throw_file_error(path, line_number, "n_points is not a whole number");
      declared_points = int(value);
      continue;
    }
    if (first == "{") {
      in_braces = true;
      continue;
    }
    if (first == "}") {
      if (!in_braces) throw_file_error(path, line_number, "'}' without '{'");
      saw_close = true;
      continue;
    }
    std::string second, extra;
    double x = 0, y = 0;
    if (!(tokens >> second) || (tokens >> extra))
      throw_file_error(path, line_number, "expected two coordinates 'x y', got " + quoted_line(line));
    if (!parse_double(first, x) || !parse_double(second, y))
      throw_file_error(path, line_number, "non-numeric coordinate in " + quoted_line(line));
    points.emplace_back(x - 1.0, y - 1.0);  // iBUG is 1-based
  }
  if (in_braces && !saw_close) throw_file_error(path, line_number, "missing closing '}'");
  if (declared_points >= 0 && declared_points != int(points.size()))
    throw_file_error(path, 0,
                     "header says n_points " + std::to_string(declared_points) + " but the file has " +
                         std::to_string(points.size()) + " points");
  if (expected_points > 0 && int(points.size()) != expected_points)
    throw_file_error(path, 0,
                     "expected " + std::to_string(expected_points) + " points, found " + std::to_string(points.size()));
  if (points.empty()) throw_file_error(path, 0, "no points");

  Shape2D shape(points.size(), 2);
  for (std::size_t i = 0; i < points.size(); ++i) shape.row(i) = points[i].transpose();
  return shape;
}

void write_pts(const std::filesystem::path& path, const Shape2D& shape) {
  std::ostringstream out;
  out << "version: 1\nn_points: " << shape.rows() << "\n{\n" << std::setprecision(10);
  for (int i = 0; i < shape.rows(); ++i) out << shape(i, 0) + 1.0 << " " << shape(i, 1) + 1.0 << "\n";
  out << "}\n";
  write_file_atomically(path, out.str());
}

Shape2D mirror_shape(const Shape2D& shape, int image_width) {
  FACETRACK_CHECK(shape.rows() == ibug68::kNumPoints);
  const auto& index = ibug68::mirror_index();
  Shape2D mirrored(shape.rows(), 2);
  for (int i = 0; i < shape.rows(); ++i) {
    mirrored(index[i], 0) = (image_width - 1) - shape(i, 0);
    mirrored(index[i], 1) = shape(i, 1);
  }
  return mirrored;
}

std::pair<cv::Mat, Shape2D> mirror(const cv::Mat& image, const Shape2D& shape) {
  cv::Mat flipped;
  cv::flip(image, flipped, 1);
  return {flipped, mirror_shape(shape, image.cols)};
}

}  // namespace facetrack
