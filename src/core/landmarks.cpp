#include "facetrack/core/landmarks.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <vector>

#include "facetrack/core/check.hpp"
#include "facetrack/core/csv.hpp"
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

// Tokens separated by spaces and tabs.
std::vector<std::string> tokens_of(const std::string& line) {
  std::vector<std::string> tokens;
  std::size_t pos = 0;
  while (pos < line.size()) {
    const std::size_t start = line.find_first_not_of(" \t", pos);
    if (start == std::string::npos) break;
    pos = std::min(line.find_first_of(" \t", start), line.size());
    tokens.push_back(line.substr(start, pos - start));
  }
  return tokens;
}

// The state of a .pts file being read: its header and the points so far.
struct PtsReading {
  std::vector<Eigen::Vector2d> points;
  int declared_points = -1;
  bool in_braces = false;
  bool saw_close = false;
};

// One non-blank line of a .pts file.
void read_pts_line(const std::vector<std::string>& tokens, const std::string& line, const TextLines& at,
                   PtsReading& pts) {
  const std::string& first = tokens[0];
  if (pts.saw_close) at.fail("unexpected text after the closing '}'");
  if (first == "version:") return;
  if (first == "n_points:") {
    double value = 0;
    if (tokens.size() < 2 || !parse_number(tokens[1], value) || value < 0 || value > 1e6 || value != std::floor(value))
      at.fail("n_points is not a whole number");
    pts.declared_points = static_cast<int>(value);
    return;
  }
  if (first == "{" && tokens.size() == 1) {
    pts.in_braces = true;
    return;
  }
  if (first == "}" && tokens.size() == 1) {
    if (!pts.in_braces) at.fail("'}' without '{'");
    pts.saw_close = true;
    return;
  }
  double x = 0, y = 0;
  if (tokens.size() != 2) at.fail("expected two coordinates 'x y', got " + in_quotes(line));
  if (!parse_number(tokens[0], x) || !parse_number(tokens[1], y))
    at.fail("non-numeric coordinate in " + in_quotes(line));
  pts.points.emplace_back(x - 1.0, y - 1.0);  // iBUG is 1-based
}

}  // namespace

Shape2D read_pts(const std::filesystem::path& path, int expected_points) {
  TextLines lines(path, "landmark file");
  PtsReading pts;
  for (std::string line; lines.next(line);) {
    const std::vector<std::string> tokens = tokens_of(line);
    if (!tokens.empty()) read_pts_line(tokens, line, lines, pts);
  }
  if (pts.in_braces && !pts.saw_close) lines.fail("missing closing '}'");
  const std::size_t count = pts.points.size();
  if (pts.declared_points >= 0 && static_cast<std::size_t>(pts.declared_points) != count)
    throw_file_error(path, 0,
                     "header says n_points " + std::to_string(pts.declared_points) + " but the file has " +
                         std::to_string(count) + " points");
  if (expected_points > 0 && count != static_cast<std::size_t>(expected_points))
    throw_file_error(path, 0,
                     "expected " + std::to_string(expected_points) + " points, found " + std::to_string(count));
  if (count == 0) throw_file_error(path, 0, "no points");

  Shape2D shape(count, 2);
  for (std::size_t i = 0; i < count; ++i) shape.row(i) = pts.points[i].transpose();
  // Every error measure divides by the distance between the outer eye corners: a markup where
  // they coincide is broken, and refused here for ft-train as it is for ft-eval.
  if (expected_points == ibug68::kNumPoints && !(ibug68::inter_ocular_distance(shape) > 0.0))
    throw_file_error(path, 0, "the outer eye corners (points 37 and 46) coincide");
  return shape;
}

void write_pts(const std::filesystem::path& path, const Shape2D& shape) {
  std::string text = "version: 1\nn_points: " + std::to_string(shape.rows()) + "\n{\n";
  for (int i = 0; i < shape.rows(); ++i) {
    append_general(text, shape(i, 0) + 1.0, 10);
    text += " ";
    append_general(text, shape(i, 1) + 1.0, 10);
    text += "\n";
  }
  text += "}\n";
  write_file_atomically(path, text);
}

Shape2D mirror_shape(const Shape2D& shape, int image_width, double label_x_offset) {
  FACETRACK_CHECK(shape.rows() == ibug68::kNumPoints);
  const auto& index = ibug68::mirror_index();
  Shape2D mirrored(shape.rows(), 2);
  for (int i = 0; i < shape.rows(); ++i) {
    mirrored(index[i], 0) = (image_width - 1) - shape(i, 0) + 2.0 * label_x_offset;
    mirrored(index[i], 1) = shape(i, 1);
  }
  return mirrored;
}

std::pair<cv::Mat, Shape2D> mirror(const cv::Mat& image, const Shape2D& shape, double label_x_offset) {
  cv::Mat flipped;
  cv::flip(image, flipped, 1);
  return {flipped, mirror_shape(shape, image.cols, label_x_offset)};
}

cv::Mat occlude_lower_face(const cv::Mat& image, const Shape2D& shape, const LowerFaceOccluder& occluder,
                           std::uint64_t noise_seed) {
  FACETRACK_CHECK(image.type() == CV_8UC1 && shape.rows() == ibug68::kNumPoints);
  const Eigen::Vector2d chin = shape.row(8).transpose();
  const Eigen::Vector2d nose = shape.row(33).transpose();
  const double length = (nose - chin).norm();
  const double inter_ocular = ibug68::inter_ocular_distance(shape);
  if (!(length > 0.0 && inter_ocular > 0.0)) return image.clone();
  // `up` points from the line towards the eyes, `along` runs along the line.
  const double tilt = occluder.tilt_degrees * M_PI / 180.0;
  const Eigen::Vector2d up = Eigen::Rotation2Dd(tilt) * ((nose - chin) / length);
  const Eigen::Vector2d along(-up.y(), up.x());
  const Eigen::Vector2d on_line = chin + occluder.height * (nose - chin);

  cv::Mat noise(image.size(), CV_32F);
  cv::RNG rng(noise_seed);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, std::max(occluder.noise, 0.0));
  cv::Mat out = image.clone();
  for (int y = 0; y < out.rows; ++y) {
    std::uint8_t* row = out.ptr<std::uint8_t>(y);
    const float* jitter = noise.ptr<float>(y);
    for (int x = 0; x < out.cols; ++x) {
      const Eigen::Vector2d d = Eigen::Vector2d(x, y) - on_line;
      if (d.dot(up) > 0.0) continue;  // the eyes' side: seen
      const double grey = occluder.level + occluder.shading * d.dot(along) / inter_ocular + jitter[x];
      row[x] = cv::saturate_cast<std::uint8_t>(grey);
    }
  }
  return out;
}

}  // namespace facetrack
