// ft-eval end to end: synthetic truth and results with known errors, and the figures printed.

#include <algorithm>
#include <catch2/catch.hpp>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "facetrack/core/landmarks.hpp"
#include "facetrack/core/results_csv.hpp"
#include "run_tool.hpp"
#include "test_data.hpp"

using namespace facetrack;
using facetrack::testing::TempDir;

namespace {

using Run = facetrack::testing::ToolRun;
Run run_eval(const std::string& arguments) {
  return facetrack::testing::run_tool("ft-eval " + arguments);
}

// A 68-point face whose outer eye corners are 50 px apart, so a shift of d px is an NME of d/50.
Shape2D truth_face(double offset) {
  Shape2D shape(ibug68::kNumPoints, 2);
  for (int i = 0; i < shape.rows(); ++i) shape.row(i) << offset + i, 100.0 + 3 * (i % 5);
  shape.row(ibug68::kRightEyeOuter) << offset + 10, 80.0;
  shape.row(ibug68::kLeftEyeOuter) << offset + 60, 80.0;
  return shape;
}

ImageResult shifted_by(const std::string& file, const Shape2D& truth, double pixels) {
  Shape2D shape = truth;
  shape.col(0).array() += pixels;
  return {file, true, 1.0, shape};
}

// Truth s1, s2, s3 and two result files:
//   a.csv: s1 1 px off (NME 2%), s2 2 px (4%), s3 5 px (10%: a failure)
//   b.csv: s1 0.5 px (1%), s2 not found, s3 1 px (2%)
struct Fixture {
  TempDir dir;
  Fixture() {
    std::filesystem::create_directory(dir / "truth");
    const Shape2D s1 = truth_face(0), s2 = truth_face(20), s3 = truth_face(40);
    write_pts(dir / "truth" / "s1.pts", s1);
    write_pts(dir / "truth" / "s2.pts", s2);
    write_pts(dir / "truth" / "s3.pts", s3);
    write_image_results_csv(dir / "a.csv", {shifted_by("imgs/s1.jpg", s1, 1), shifted_by("imgs/s2.jpg", s2, 2),
                                            shifted_by("imgs/s3.jpg", s3, 5)});
    write_image_results_csv(dir / "b.csv",
                            {shifted_by("s1.png", s1, 0.5), {"s2.png", false, 0.0, {}}, shifted_by("s3.png", s3, 1)});
  }
  std::string path(const std::string& name) const { return (dir / name).string(); }
  std::string truth() const { return "--truth " + path("truth"); }
};

// The cells of the table row of `label` in the section whose title starts with `section`.
std::vector<std::string> table_row(const std::string& output, const std::string& section, const std::string& label) {
  std::istringstream lines(output);
  bool in_section = false;
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind(section, 0) == 0) in_section = true;
    std::istringstream cells(line);
    std::vector<std::string> row{std::istream_iterator<std::string>(cells), std::istream_iterator<std::string>()};
    if (in_section && !row.empty() && row[0] == label) return row;
  }
  FAIL("no row '" << label << "' in section '" << section << "' of:\n" << output);
  return {};
}

int line_count(const std::string& text) {
  return static_cast<int>(std::count(text.begin(), text.end(), '\n'));
}

}  // namespace

TEST_CASE("ft-eval prints the known errors of each CSV and of the common subset") {
  Fixture f;
  const Run r = run_eval(f.truth() + " --csv " + f.path("a.csv") + " " + f.path("b.csv"));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("mean%") && Catch::Contains("AUC@8%") && Catch::Contains("lips%"));

  // columns: csv images found mean% median% failed% AUC jaw% brows% nose% eyes% lips% RMSE IOD
  const auto a = table_row(r.output, "All rows", "a");
  REQUIRE(a.size() == 14);
  CHECK(a[1] == "3");
  CHECK(a[2] == "3");
  CHECK(a[3] == "5.33");                                                   // (2 + 4 + 10) / 3
  CHECK(a[4] == "4.00");                                                   // median
  CHECK(a[5] == "33.3");                                                   // s3 is above 8%
  CHECK(a[6] == "0.4167");                                                 // ((8-2) + (8-4) + 0) / 8 / 3
  for (int region = 7; region < 12; ++region) CHECK(a[region] == "5.33");  // the same shift everywhere
  CHECK(a[12] == "2.67");                                                  // (1 + 2 + 5) / 3 px
  CHECK(a[13] == "50.0");

  const auto b = table_row(r.output, "All rows", "b");
  CHECK(b[2] == "2");
  CHECK(b[3] == "1.50");
  CHECK(b[5] == "33.3");    // the image not found
  CHECK(b[6] == "0.5417");  // ((8-1) + 0 + (8-2)) / 8 / 3

  CHECK_THAT(r.output, Catch::Contains("Common subset: the 2 images found by every source"));
  const auto common_a = table_row(r.output, "Common subset", "a");
  CHECK(common_a[1] == "2");
  CHECK(common_a[3] == "6.00");  // s1 and s3 only
  CHECK(common_a[5] == "50.0");
  CHECK(common_a[6] == "0.3750");
  const auto common_b = table_row(r.output, "Common subset", "b");
  CHECK(common_b[3] == "1.50");
  CHECK(common_b[6] == "0.8125");
}

TEST_CASE("ft-eval --threshold moves the failures and the AUC's range") {
  Fixture f;
  const Run r = run_eval(f.truth() + " --csv " + f.path("a.csv") + " --threshold 0.12");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const auto a = table_row(r.output, "All rows", "a");
  CHECK(a[5] == "0.0");
  CHECK(a[6] == "0.5556");  // ((12-2) + (12-4) + (12-10)) / 12 / 3
  CHECK_THAT(r.output, Catch::Contains("AUC@12%"));
}

TEST_CASE("ft-eval writes the curves as a PNG and every row's errors as a CSV") {
  Fixture f;
  const Run r = run_eval(f.truth() + " --csv " + f.path("a.csv") + " " + f.path("b.csv") + " --plot " +
                         f.path("ced.png") + " --per-image " + f.path("errors.csv"));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const cv::Mat plot = cv::imread(f.path("ced.png"));
  CHECK(plot.cols >= 600);
  CHECK(plot.rows >= 400);

  std::ifstream in(f.dir / "errors.csv");
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  REQUIRE(lines.size() == 7);  // the header and 3 + 3 rows
  CHECK(lines[0] == "csv,file,found,nme,jaw,brows,nose,eyes,lips,rmse_px,iod_px");
  CHECK(lines[1].rfind("a,imgs/s1.jpg,1,0.020000,", 0) == 0);
  CHECK(lines[5] == "b,s2.png,0,,,,,,,,50.0000");
}

TEST_CASE("ft-eval refuses bad input with exit code 1 and one clear line") {
  Fixture f;
  SECTION("missing CSV") {
    const Run r = run_eval(f.truth() + " --csv " + f.path("none.csv"));
    CHECK(r.exit_code == 1);
    CHECK_THAT(r.output, Catch::StartsWith("ft-eval: error: ") && Catch::Contains("none.csv: results CSV not found"));
    CHECK(line_count(r.output) == 1);
  }
  SECTION("malformed CSV") {
    std::ofstream(f.dir / "bad.csv") << image_results_csv_header() << "\ns1.jpg,1,0.5,1,2,3\n";
    const Run r = run_eval(f.truth() + " --csv " + f.path("a.csv") + " " + f.path("bad.csv"));
    CHECK(r.exit_code == 1);
    CHECK_THAT(r.output, Catch::StartsWith("ft-eval: error: ") && Catch::Contains("bad.csv:2: expected 139 columns"));
    CHECK(line_count(r.output) == 1);
  }
  SECTION("missing truth for a row names both files") {
    write_image_results_csv(f.dir / "c.csv", {shifted_by("s1.jpg", truth_face(0), 1), {"s9.jpg", false, 0, {}}});
    const Run r = run_eval(f.truth() + " --csv " + f.path("c.csv"));
    CHECK(r.exit_code == 1);
    CHECK_THAT(r.output,
               Catch::Contains("c.csv: no truth for the row 's9.jpg'") && Catch::Contains("s9.pts not found"));
    CHECK(line_count(r.output) == 1);

    const Run skipped = run_eval(f.truth() + " --skip-missing --csv " + f.path("c.csv"));
    INFO(skipped.output);
    CHECK(skipped.exit_code == 0);
    CHECK(table_row(skipped.output, "All rows", "c")[1] == "1");
    CHECK_THAT(skipped.output, Catch::Contains("1 rows without a truth file left out"));
  }
  SECTION("two rows for one image") {
    write_image_results_csv(f.dir / "d.csv", {{"x/s1.jpg", false, 0, {}}, {"y/s1.png", false, 0, {}}});
    const Run r = run_eval(f.truth() + " --csv " + f.path("d.csv"));
    CHECK(r.exit_code == 1);
    CHECK_THAT(r.output, Catch::Contains("two rows for the image 's1'"));
  }
  SECTION("missing truth folder") {
    const Run r = run_eval("--truth " + f.path("nowhere") + " --csv " + f.path("a.csv"));
    CHECK(r.exit_code == 1);
    CHECK_THAT(r.output, Catch::Contains("nowhere: truth folder not found"));
  }
  SECTION("a threshold that is not a fraction") {
    const Run r = run_eval(f.truth() + " --csv " + f.path("a.csv") + " --threshold 8");
    CHECK(r.exit_code == 2);  // a usage mistake, like a parse error
    CHECK_THAT(r.output, Catch::Contains("--threshold") && Catch::EndsWith("(see --help)\n"));
  }
}

TEST_CASE("ft-eval --images fits real photos with each method from the same detections", "[shared]") {
  FACETRACK_REQUIRE_SHARED(photos, "data/300w-train");
  FACETRACK_REQUIRE_SHARED(dev_list, "data/300w-train-dev.txt");
  TempDir dir;
  // The first few dev images, by name relative to --image-root.
  {
    std::ifstream dev(dev_list);
    std::ofstream list(dir / "few.txt");
    int kept = 0;
    for (std::string line; kept < 6 && std::getline(dev, line);)
      if (!line.empty() && line[0] != '#') list << line << "\n", ++kept;
  }
  const std::string images =
      "--truth " + photos.string() + " --images " + (dir / "few.txt").string() + " --image-root " + photos.string();
  // The shipped model (the default): it was trained on all 2,012 images, these included, so the
  // figures check that the fits work, not how well they generalise.
  const Run r = run_eval(images + " --method clm clm+aam --per-image " + (dir / "rows.csv").string());
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const auto clm = table_row(r.output, "All rows", "fit:clm");
  const auto aam = table_row(r.output, "All rows", "fit:clm+aam");
  CHECK(clm[1] == "6");
  CHECK(aam[1] == "6");
  // Both methods fit from one detection per image, so they find the same faces.
  CHECK(clm[2] == aam[2]);
  CHECK(std::stoi(clm[2]) >= 5);
  CHECK(std::stod(clm[3]) < 6.0);
  CHECK(std::stod(aam[3]) < 6.0);
  // Two threads give the same table.
  const Run threaded = run_eval(images + " --method clm clm+aam --threads 2");
  REQUIRE(threaded.exit_code == 0);
  CHECK(table_row(threaded.output, "All rows", "fit:clm") == clm);
  CHECK(table_row(threaded.output, "All rows", "fit:clm+aam") == aam);
  // One header line and one line per image and method.
  std::ifstream rows(dir / "rows.csv");
  CHECK(line_count(std::string(std::istreambuf_iterator<char>(rows), {})) == 1 + 2 * 6);
}

TEST_CASE("ft-eval --images: an image without truth is one clear error, or left out with --skip-missing") {
  Fixture f;
  cv::imwrite(f.path("no_such_face.jpg"), cv::Mat(64, 64, CV_8U, cv::Scalar(128)));
  const std::string images = f.truth() + " --images " + f.path("no_such_face.jpg") + " --method clm";
  const Run missing = run_eval(images);
  CHECK(missing.exit_code == 1);
  CHECK_THAT(missing.output, Catch::StartsWith("ft-eval: error: ") && Catch::Contains("no_such_face.jpg: no truth") &&
                                 Catch::Contains("no_such_face.pts not found"));
  CHECK(line_count(missing.output) == 1);
  // Left out, nothing is left to evaluate: still one clear line.
  const Run skipped = run_eval(images + " --skip-missing");
  CHECK(skipped.exit_code == 1);
  CHECK_THAT(skipped.output, Catch::Contains("no image has a truth file"));
}

TEST_CASE("ft-eval needs results CSVs or images to fit") {
  Fixture f;
  const Run r = run_eval(f.truth());
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::StartsWith("ft-eval: error: ") && Catch::Contains("nothing to evaluate"));
  CHECK(line_count(r.output) == 1);
  const Run bad_method = run_eval(f.truth() + " --images " + f.path("truth") + " --method aam");
  CHECK(bad_method.exit_code != 0);
}
