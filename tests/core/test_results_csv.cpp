#include <catch2/catch.hpp>
#include <fstream>
#include <sstream>

#include "facetrack/core/error.hpp"
#include "facetrack/core/results_csv.hpp"
#include "test_data.hpp"

using namespace facetrack;
using facetrack::testing::TempDir;

namespace {

ImageResult found(const std::string& file, double confidence, unsigned seed) {
  std::srand(seed);
  return {file, true, confidence, Shape2D::Random(68, 2) * 100.0 + Shape2D::Constant(68, 2, 120.0)};
}

std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// A valid file of one success row, as lines, for the malformed-file tests to spoil.
std::vector<std::string> valid_lines() {
  TempDir dir;
  write_image_results_csv(dir / "ok.csv", {found("a.jpg", 1.0, 1)});
  std::ifstream in(dir / "ok.csv");
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

// `line` with its field `index` replaced (no quoting: the test lines have none).
std::string with_field(const std::string& line, int index, const std::string& value) {
  std::vector<std::string> fields(1);
  for (char c : line) {
    if (c == ',') {
      fields.emplace_back();
    } else {
      fields.back().push_back(c);
    }
  }
  fields.at(index) = value;
  std::string result = fields[0];
  for (std::size_t i = 1; i < fields.size(); ++i) result += "," + fields[i];
  return result;
}

std::string joined(const std::vector<std::string>& lines) {
  std::string text;
  for (const auto& line : lines) text += line + "\n";
  return text;
}

}  // namespace

TEST_CASE("results CSV round trip, with failures and awkward file names") {
  TempDir dir;
  const std::vector<ImageResult> results{found("images/a.jpg", 0.75, 1),
                                         {"b.png", false, 0.0, {}},
                                         found("odd, \"quoted\" name.jpg", -1.5, 2),
                                         {"c.jpg", false, 0.25, {}}};
  write_image_results_csv(dir / "r.csv", results);
  const std::vector<ImageResult> back = read_image_results_csv(dir / "r.csv");
  REQUIRE(back.size() == results.size());
  for (std::size_t i = 0; i < results.size(); ++i) {
    INFO("row " << i);
    CHECK(back[i].file == results[i].file);
    CHECK(back[i].success == results[i].success);
    CHECK(back[i].confidence == Approx(results[i].confidence));
    if (results[i].success) {
      REQUIRE(back[i].shape.rows() == 68);
      CHECK((back[i].shape - results[i].shape).cwiseAbs().maxCoeff() < 5.1e-5);  // 4 decimals
    } else {
      CHECK(back[i].shape.size() == 0);
    }
  }
}

TEST_CASE("results CSV layout: the exact header, x before y, empty fields for failures") {
  TempDir dir;
  ImageResult result{"a.jpg", true, 2.0, Shape2D::Zero(68, 2)};
  result.shape(0, 0) = 1.5;
  result.shape(0, 1) = 7.25;
  write_image_results_csv(dir / "r.csv", {result, {"dir/b.jpg", false, 0.0, {}}});
  std::istringstream text(read_text(dir / "r.csv"));
  std::string header, success_row, failure_row;
  std::getline(text, header);
  std::getline(text, success_row);
  std::getline(text, failure_row);

  CHECK(header.rfind("file,success,confidence,x_0,x_1,", 0) == 0);
  CHECK_THAT(header, Catch::Contains(",x_67,y_0,") && Catch::EndsWith(",y_66,y_67"));
  CHECK(success_row.rfind("a.jpg,1,2,1.5000,0.0000,", 0) == 0);
  CHECK_THAT(success_row, Catch::Contains(",0.0000,7.2500,0.0000,"));  // x_67, y_0, y_1
  CHECK(failure_row == "dir/b.jpg,0,0" + std::string(136, ','));
}

TEST_CASE("results CSV accepts CRLF line ends and blank lines") {
  TempDir dir;
  std::string text;
  for (const auto& line : valid_lines()) text += line + "\r\n\r\n";
  std::ofstream(dir / "crlf.csv") << text;
  const auto results = read_image_results_csv(dir / "crlf.csv");
  REQUIRE(results.size() == 1);
  CHECK(results[0].file == "a.jpg");
}

TEST_CASE("malformed results CSV files name the file and the line") {
  TempDir dir;
  std::vector<std::string> lines = valid_lines();
  REQUIRE(lines.size() == 2);
  const std::string failure = "b.jpg,0,0" + std::string(136, ',');
  auto check_error = [&](const std::vector<std::string>& content, const std::string& where, const std::string& what) {
    std::ofstream(dir / "bad.csv") << joined(content);
    CHECK_THROWS_WITH(read_image_results_csv(dir / "bad.csv"), Catch::Contains(where) && Catch::Contains(what));
  };

  SECTION("bad header") {
    lines[0] = "file,success,confidence,x0";
    check_error(lines, "bad.csv:1:", "bad header");
  }
  SECTION("wrong column count") {
    check_error({lines[0], failure, lines[1] + ",3.0"}, "bad.csv:3:", "expected 139 columns, found 140");
  }
  SECTION("non-numeric coordinate, with its column") {
    check_error({lines[0], with_field(lines[1], 3 + 68 + 5, "1.2.3")},
                "bad.csv:2:", "column y_5: non-numeric value '1.2.3'");
  }
  SECTION("non-numeric confidence") {
    check_error({lines[0], "b.jpg,0,high" + std::string(136, ',')}, "bad.csv:2:", "column confidence");
  }
  SECTION("success that is not 0 or 1") {
    check_error({lines[0], "b.jpg,yes,0" + std::string(136, ',')}, "bad.csv:2:", "expected 0 or 1");
  }
  SECTION("empty coordinate on a success row") {
    check_error({lines[0], "b.jpg,1,0" + std::string(136, ',')}, "bad.csv:2:", "column x_0: empty coordinate");
  }
  SECTION("coordinates on a failure row") {
    check_error({lines[0], with_field(lines[1], 1, "0")}, "bad.csv:2:", "column x_0: a failure row");
  }
  SECTION("unterminated quote") {
    check_error({lines[0], "\"b.jpg,0,0" + std::string(136, ',')}, "bad.csv:2:", "unterminated quoted field");
  }
  SECTION("text after a closing quote") {
    check_error({lines[0], "\"b\".jpg,0,0" + std::string(136, ',')},
                "bad.csv:2:", "after the closing quote of field 1");
  }
  SECTION("empty file") {
    check_error({}, "bad.csv", "empty file");
  }
  SECTION("missing file") {
    CHECK_THROWS_WITH(read_image_results_csv(dir / "none.csv"), Catch::Contains("none.csv: results CSV not found"));
  }
}

TEST_CASE("writing refuses results that could not be read back") {
  TempDir dir;
  CHECK_THROWS_WITH(write_image_results_csv(dir / "r.csv", {{"a.jpg", true, 0.0, Shape2D::Zero(5, 2)}}),
                    Catch::Contains("a.jpg") && Catch::Contains("68 points"));
  Shape2D nan_shape = Shape2D::Zero(68, 2);
  nan_shape(3, 1) = std::nan("");
  CHECK_THROWS_AS(write_image_results_csv(dir / "r.csv", {{"a.jpg", true, 0.0, nan_shape}}), Error);
  CHECK_THROWS_AS(write_image_results_csv(dir / "r.csv", {{"a\nb.jpg", false, 0.0, {}}}), Error);
  CHECK_FALSE(std::filesystem::exists(dir / "r.csv"));
}

TEST_CASE("csv_field quotes only what needs it") {
  CHECK(csv_field("plain/name.jpg") == "plain/name.jpg");
  CHECK(csv_field("a,b") == "\"a,b\"");
  CHECK(csv_field("say \"hi\"") == "\"say \"\"hi\"\"\"");
}
