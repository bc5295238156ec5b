#include <catch2/catch.hpp>
#include <fstream>
#include <opencv2/core.hpp>

#include "facetrack/core/error.hpp"
#include "facetrack/core/landmarks.hpp"
#include "model_fixtures.hpp"
#include "test_data.hpp"

using namespace facetrack;
using facetrack::testing::TempDir;

namespace {

void write_text(const std::filesystem::path& p, const std::string& text) {
  std::ofstream(p) << text;
}

std::string numbered_points(int n) {
  std::string text;
  for (int i = 0; i < n; ++i) text += std::to_string(i + 1) + " " + std::to_string(2 * i + 1) + ".5\n";
  return text;
}

}  // namespace

TEST_CASE("pts files are read with and without header, converted to 0-based") {
  TempDir dir;
  write_text(dir / "h.pts", "version: 1\nn_points:  68\n{\n" + numbered_points(68) + "}\n");
  write_text(dir / "bare.pts", numbered_points(68));
  for (const char* name : {"h.pts", "bare.pts"}) {
    const Shape2D s = read_pts(dir / name);
    REQUIRE(s.rows() == 68);
    CHECK(s(0, 0) == 0.0);
    CHECK(s(0, 1) == 0.5);
    CHECK(s(67, 0) == 67.0);
    CHECK(s(67, 1) == Approx(134.5));
  }
}

TEST_CASE("pts round trip through write_pts") {
  TempDir dir;
  Shape2D s = Shape2D::Random(68, 2) * 100.0;
  write_pts(dir / "a.pts", s);
  const Shape2D back = read_pts(dir / "a.pts");
  CHECK((back - s).cwiseAbs().maxCoeff() < 1e-7);
}

TEST_CASE("bad pts files name the file and the line") {
  TempDir dir;
  SECTION("wrong point count") {
    write_text(dir / "short.pts", "version: 1\nn_points: 67\n{\n" + numbered_points(67) + "}\n");
    CHECK_THROWS_WITH(read_pts(dir / "short.pts"),
                      Catch::Contains("short.pts") && Catch::Contains("expected 68 points, found 67"));
  }
  SECTION("header disagrees with the points") {
    write_text(dir / "lie.pts", "version: 1\nn_points: 68\n{\n" + numbered_points(60) + "}\n");
    CHECK_THROWS_WITH(read_pts(dir / "lie.pts"), Catch::Contains("n_points 68") && Catch::Contains("60"));
  }
  SECTION("non-numeric value, with its line") {
    write_text(dir / "nan.pts", "version: 1\nn_points: 68\n{\n1 2\n3 abc\n" + numbered_points(66) + "}\n");
    CHECK_THROWS_WITH(read_pts(dir / "nan.pts"), Catch::Contains("nan.pts:5") && Catch::Contains("non-numeric"));
  }
  SECTION("three values on a line") {
    write_text(dir / "three.pts", "1 2 3\n");
    CHECK_THROWS_WITH(read_pts(dir / "three.pts"), Catch::Contains("three.pts:1"));
  }
  SECTION("missing file") {
    CHECK_THROWS_AS(read_pts(dir / "none.pts"), Error);
  }
  SECTION("unclosed brace") {
    write_text(dir / "open.pts", "{\n" + numbered_points(68));
    CHECK_THROWS_WITH(read_pts(dir / "open.pts"), Catch::Contains("missing closing"));
  }
}

// Issue 20: a UTF-8 byte order mark was refused and CR-only line ends gave "found 0 points".
TEST_CASE("pts files from any editor: a byte order mark, CR LF or CR-only line ends") {
  TempDir dir;
  std::string lf = "version: 1\nn_points: 68\n{\n" + numbered_points(68) + "}\n";
  std::string crlf, cr;
  for (char c : lf) {
    crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
    cr += c == '\n' ? '\r' : c;
  }
  write_text(dir / "lf.pts", lf);
  write_text(dir / "bom.pts", "\xef\xbb\xbf" + lf);
  write_text(dir / "crlf.pts", crlf);
  write_text(dir / "cr.pts", cr);
  const Shape2D expected = read_pts(dir / "lf.pts");
  for (const char* name : {"bom.pts", "crlf.pts", "cr.pts"}) {
    INFO(name);
    CHECK(read_pts(dir / name) == expected);
  }
}

// Issue 20: ft-train accepted a markup whose outer eye corners coincide, which ft-eval refuses.
TEST_CASE("a 68-point markup whose outer eye corners coincide is refused when read") {
  TempDir dir;
  std::string points;
  for (int i = 0; i < 68; ++i)
    points +=
        (i == 45 ? std::string("37 73.5") : std::to_string(i + 1) + " " + std::to_string(2 * i + 1) + ".5") + "\n";
  write_text(dir / "eyes.pts", points);
  CHECK_THROWS_WITH(read_pts(dir / "eyes.pts"),
                    Catch::Contains("eyes.pts: the outer eye corners (points 37 and 46) coincide"));
  CHECK(read_pts(dir / "eyes.pts", 0).rows() == 68);  // any markup: no iBUG eye corners to check
}

// Issue 20: a binary file given as a .pts quotes its line printably.
TEST_CASE("a binary .pts is refused with its bytes escaped") {
  TempDir dir;
  write_text(dir / "bin.pts", std::string("\x01\x02 \xff\x00z\n", 7));
  CHECK_THROWS_WITH(read_pts(dir / "bin.pts"),
                    Catch::Contains("bin.pts:1: non-numeric coordinate in '\\x01\\x02 \\xff\\x00z'"));
}

TEST_CASE("write_pts refuses an unwritable path and leaves no file") {
  TempDir dir;
  CHECK_THROWS_AS(write_pts(dir / "no-such-folder" / "a.pts", Shape2D::Zero(68, 2)), Error);
  CHECK_FALSE(std::filesystem::exists(dir / "no-such-folder"));
}

TEST_CASE("the iBUG-68 mirror permutation, point by point") {
  const auto& m = ibug68::mirror_index();
  // Jaw: 0 <-> 16 ... 7 <-> 9, chin 8 stays.
  for (int i = 0; i <= 16; ++i) CHECK(m[i] == 16 - i);
  // Brows: 17..21 <-> 26..22.
  for (int i = 17; i <= 26; ++i) CHECK(m[i] == 43 - i);
  // Nose ridge stays; nose wings swap, 33 stays.
  for (int i = 27; i <= 30; ++i) CHECK(m[i] == i);
  CHECK(m[31] == 35);
  CHECK(m[32] == 34);
  CHECK(m[33] == 33);
  CHECK(m[34] == 32);
  CHECK(m[35] == 31);
  // Eyes: outer corners 36 <-> 45, inner 39 <-> 42, upper lids 37 <-> 44, 38 <-> 43, lower
  // lids 40 <-> 47, 41 <-> 46.
  const int eyes[][2] = {{36, 45}, {37, 44}, {38, 43}, {39, 42}, {40, 47}, {41, 46}};
  for (const auto& p : eyes) {
    CHECK(m[p[0]] == p[1]);
    CHECK(m[p[1]] == p[0]);
  }
  // Outer lips: corners 48 <-> 54, 51 and 57 stay.
  const int lips[][2] = {{48, 54}, {49, 53}, {50, 52}, {51, 51}, {55, 59}, {56, 58},
                         {57, 57}, {60, 64}, {61, 63}, {62, 62}, {65, 67}, {66, 66}};
  for (const auto& p : lips) {
    CHECK(m[p[0]] == p[1]);
    CHECK(m[p[1]] == p[0]);
  }
  for (int i = 0; i < 68; ++i) CHECK(m[m[i]] == i);
}

TEST_CASE("mirroring an image and its shape keeps landmarks on their pixels") {
  cv::Mat image = cv::Mat::zeros(50, 80, CV_8U);
  Shape2D shape = Shape2D::Zero(68, 2);
  for (int i = 0; i < 68; ++i) shape.row(i) << 5 + i % 60, 10 + i % 30;
  image.at<std::uint8_t>(static_cast<int>(shape(36, 1)), static_cast<int>(shape(36, 0))) = 200;
  const auto [flipped, flipped_shape] = mirror(image, shape);
  // Point 36 of the original becomes point 45, on the same (flipped) pixel.
  const int x = static_cast<int>(flipped_shape(45, 0));
  const int y = static_cast<int>(flipped_shape(45, 1));
  CHECK(flipped_shape(45, 0) == 79 - shape(36, 0));
  CHECK(flipped.at<std::uint8_t>(y, x) == 200);
  const Shape2D twice = mirror_shape(flipped_shape, 80);
  CHECK((twice - shape).cwiseAbs().maxCoeff() < 1e-12);
}

TEST_CASE("mirroring a real face keeps point 36 on the image's left", "[shared]") {
  FACETRACK_REQUIRE_SHARED(pts, "data/300w-train/lfpw_trainset_image_0001.pts");
  const Shape2D s = read_pts(pts);
  const Shape2D m = mirror_shape(s, 400);
  CHECK(s(36, 0) < s(45, 0));
  CHECK(m(36, 0) < m(45, 0));
  CHECK(m(0, 0) < m(16, 0));
  CHECK(m(48, 0) < m(54, 0));
  CHECK(ibug68::inter_ocular_distance(m) == Approx(ibug68::inter_ocular_distance(s)));
}

TEST_CASE("a lower-face occluder hides the chin's side of its line, turned with the face, and no more") {
  const cv::Mat image(200, 200, CV_8U, cv::Scalar(77));
  const Shape2D face = facetrack::testing::synthetic_face(100, 100);  // chin at y 150, the nose's base at 114
  LowerFaceOccluder occluder;
  occluder.height = 0.5;  // the line at y 132
  occluder.level = 200.0;
  const cv::Mat hidden = occlude_lower_face(image, face, occluder);
  CHECK(hidden.at<std::uint8_t>(131, 100) == 77);
  CHECK(hidden.at<std::uint8_t>(133, 100) == 200);
  CHECK(hidden.at<std::uint8_t>(199, 0) == 200);
  CHECK(hidden.at<std::uint8_t>(0, 0) == 77);
  CHECK(image.at<std::uint8_t>(199, 0) == 77);  // the input is left as it was

  // A face lying on its side (its chin towards +x): the occluder follows it.
  Shape2D turned(68, 2);
  turned.col(0) = face.col(1);
  turned.col(1) = (200.0 - face.col(0).array()).matrix();
  const cv::Mat side = occlude_lower_face(image, turned, occluder);
  CHECK(side.at<std::uint8_t>(100, 131) == 77);
  CHECK(side.at<std::uint8_t>(100, 133) == 200);
  CHECK(side.at<std::uint8_t>(199, 100) == 77);

  // Tilted, the line is lower on one side of the face than on the other; shaded, the grey runs
  // along it; with noise, the surface is no longer flat.
  occluder.tilt_degrees = 20.0;
  const cv::Mat tilted = occlude_lower_face(image, face, occluder);
  int left_edge = 0, right_edge = 0;
  while (tilted.at<std::uint8_t>(left_edge, 60) == 77) ++left_edge;
  while (tilted.at<std::uint8_t>(right_edge, 140) == 77) ++right_edge;
  CHECK(std::abs(std::abs(left_edge - right_edge) - 80.0 * std::tan(20.0 * M_PI / 180.0)) < 2.0);
  occluder.tilt_degrees = 0.0;
  occluder.shading = 40.0;
  const cv::Mat shaded = occlude_lower_face(image, face, occluder);
  CHECK(std::abs(shaded.at<std::uint8_t>(180, 140) - shaded.at<std::uint8_t>(180, 60)) == 80);
  occluder.shading = 0.0;
  occluder.noise = 8.0;
  cv::Scalar mean, sd;
  cv::meanStdDev(occlude_lower_face(image, face, occluder)(cv::Rect(0, 150, 200, 50)), mean, sd);
  CHECK(mean[0] == Approx(200.0).margin(1.0));
  CHECK(sd[0] == Approx(8.0).margin(1.0));
}
