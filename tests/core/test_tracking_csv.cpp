// The tracking CSV (src/core/tracking_csv.cpp): what ft-track writes and ft-retarget reads.

#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>

#include "facetrack/core/error.hpp"
#include "facetrack/core/tracking_csv.hpp"
#include "test_data.hpp"

using namespace facetrack;
using facetrack::testing::TempDir;

namespace {

FrameResult sample_frame(int index, bool success) {
  FrameResult f;
  f.frame = index;
  f.timestamp = index / 25.0;
  f.success = success;
  f.confidence = 0.75;
  if (success) {
    f.shape.resize(68, 2);
    for (int i = 0; i < 68; ++i) f.shape.row(i) << 100.125 + i + index, 50.5 - 0.25 * i;
    f.rotation = Eigen::Vector3d(0.1, -0.2, 0.05 * index);
    f.scale = 11.5;
    f.translation = Eigen::Vector2d(160.5, 120.25);
    f.coefficients = {0.25, 0.0, 1.0};
  }
  return f;
}

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace

TEST_CASE("tracking CSV: header") {
  const std::string header = tracking_csv_header({"jawOpen"});
  CHECK(header.rfind("frame,timestamp,success,confidence,x_0,x_1,", 0) == 0);
  CHECK_THAT(header, Catch::Contains(",x_67,y_0,") &&
                         Catch::EndsWith(",y_67,pose_Rx,pose_Ry,pose_Rz,pose_scale,pose_Tx,pose_Ty,jawOpen"));
}

TEST_CASE("tracking CSV: round trip, with failed rows and coefficient columns") {
  TempDir dir;
  TrackingCsv csv;
  csv.coefficient_names = {"jawOpen", "eyeBlinkLeft", "eyeBlinkRight"};
  for (int i = 0; i < 6; ++i) csv.frames.push_back(sample_frame(i, i != 2));
  write_tracking_csv(dir / "t.csv", csv);

  const TrackingCsv back = read_tracking_csv(dir / "t.csv");
  CHECK(back.coefficient_names == csv.coefficient_names);
  REQUIRE(back.frames.size() == csv.frames.size());
  for (std::size_t i = 0; i < csv.frames.size(); ++i) {
    const FrameResult& a = csv.frames[i];
    const FrameResult& b = back.frames[i];
    CHECK(b.frame == a.frame);
    CHECK(b.timestamp == Approx(a.timestamp).margin(1e-6));
    CHECK(b.success == a.success);
    CHECK(b.confidence == Approx(a.confidence));
    if (!a.success) {
      CHECK(b.shape.size() == 0);
      REQUIRE(b.coefficients.size() == 3);
      CHECK(std::isnan(b.coefficients[0]));
      continue;
    }
    CHECK((b.shape - a.shape).cwiseAbs().maxCoeff() < 1e-3);
    CHECK((b.rotation - a.rotation).cwiseAbs().maxCoeff() < 1e-6);
    CHECK(b.scale == Approx(a.scale));
    CHECK((b.translation - a.translation).cwiseAbs().maxCoeff() < 1e-3);
    REQUIRE(b.coefficients.size() == 3);
    for (int k = 0; k < 3; ++k) CHECK(b.coefficients[k] == Approx(a.coefficients[k]).margin(1e-6));
  }
  // A failed row keeps every column, with empty fields.
  const std::string text = slurp(dir / "t.csv");
  CHECK_THAT(text, Catch::Contains("\n2,0.080000,0,0.75,,,,"));
}

TEST_CASE("tracking CSV: the streaming writer leaves nothing behind unless closed") {
  TempDir dir;
  {
    FrameResult frame = sample_frame(0, true);
    frame.coefficients.clear();
    TrackingCsvWriter writer(dir / "t.csv");
    writer.write(frame);
  }  // destroyed without close()
  CHECK_FALSE(std::filesystem::exists(dir / "t.csv"));
  CHECK(std::distance(std::filesystem::directory_iterator(dir.path()), std::filesystem::directory_iterator()) == 0);
  CHECK_THROWS_WITH(TrackingCsvWriter(dir / "missing" / "t.csv"), Catch::Contains("folder does not exist"));
  TrackingCsvWriter writer(dir / "u.csv", {"a"});
  CHECK_THROWS_WITH(writer.write(sample_frame(0, true)), Catch::Contains("3 coefficients for 1"));
}

TEST_CASE("tracking CSV: malformed input names file:line") {
  TempDir dir;
  TrackingCsv csv;
  for (int i = 0; i < 3; ++i) csv.frames.push_back(sample_frame(i, true));
  for (auto& f : csv.frames) f.coefficients.clear();
  write_tracking_csv(dir / "good.csv", csv);
  const std::string good = slurp(dir / "good.csv");
  auto variant = [&](const std::string& from, const std::string& to) {
    std::string text = good;
    const auto at = text.find(from);
    REQUIRE(at != std::string::npos);
    text.replace(at, from.size(), to);
    std::ofstream(dir / "bad.csv") << text;
    return dir / "bad.csv";
  };
  const std::string line3 = "bad.csv:3: ";
  CHECK_THROWS_WITH(read_tracking_csv(variant("\n1,0.040000,1,", "\n1,0.040000,2,")),
                    Catch::Contains(line3) && Catch::Contains("success"));
  CHECK_THROWS_WITH(read_tracking_csv(variant("\n1,0.040000,1,0.75,101.125", "\n1,0.040000,1,0.75,abc")),
                    Catch::Contains(line3) && Catch::Contains("x_0") && Catch::Contains("not a number"));
  CHECK_THROWS_WITH(read_tracking_csv(variant("\n1,0.040000,1,0.75,101.125", "\n1,0.040000,1,0.75,")),
                    Catch::Contains(line3) && Catch::Contains("empty on a success row"));
  CHECK_THROWS_WITH(read_tracking_csv(variant("\n1,0.040000,1,0.75,", "\n1,0.040000,1,0.75,7,")),
                    Catch::Contains(line3) && Catch::Contains("fields, the header has"));
  CHECK_THROWS_WITH(read_tracking_csv(variant(",x_5,", ",x_five,")),
                    Catch::Contains("bad.csv:1: ") && Catch::Contains("x_5"));
  std::ofstream(dir / "empty.csv") << "";
  CHECK_THROWS_WITH(read_tracking_csv(dir / "empty.csv"), Catch::Contains("empty.csv") && Catch::Contains("no header"));
  CHECK_THROWS_WITH(read_tracking_csv(dir / "nope.csv"), Catch::Contains("nope.csv: tracking CSV not found"));
}

// Issue 20: a field with a NUL byte cut the message short.
TEST_CASE("tracking CSV: a field with a NUL or other control bytes is quoted escaped") {
  TempDir dir;
  std::ofstream(dir / "nul.csv", std::ios::binary)
      << tracking_csv_header() << "\n0,0,1,1," << std::string("1\0\x1b[2J", 6) << std::string(135 + 6, ',') << "\n";
  CHECK_THROWS_WITH(read_tracking_csv(dir / "nul.csv"),
                    Catch::EndsWith("nul.csv:2: column x_0: '1\\x00\\x1b[2J' is not a number"));
}

TEST_CASE("tracking CSV: coefficient names that need quotes are quoted, and read back") {
  TempDir dir;
  TrackingCsv csv;
  csv.coefficient_names = {"mouth,open", "say \"a\"", " padded"};
  csv.frames.push_back(sample_frame(0, true));
  write_tracking_csv(dir / "q.csv", csv);
  CHECK_THAT(slurp(dir / "q.csv"), Catch::Contains(",pose_Ty,\"mouth,open\",\"say \"\"a\"\"\",\" padded\"\n"));
  const TrackingCsv back = read_tracking_csv(dir / "q.csv");
  CHECK(back.coefficient_names == csv.coefficient_names);
  CHECK(back.frames.at(0).coefficients == csv.frames[0].coefficients);
  CHECK_THROWS_WITH(TrackingCsvWriter(dir / "r.csv", {"two\nlines"}), Catch::Contains("line break"));
  CHECK_FALSE(std::filesystem::exists(dir / "r.csv"));
}

TEST_CASE("tracking CSV: a foreign CSV with spaces, other columns and no pose") {
  TempDir dir;
  std::ofstream out(dir / "foreign.csv");
  out << "frame, face_id, timestamp, confidence, success";
  for (int i = 0; i < 68; ++i) out << ", x_" << i;
  for (int i = 0; i < 68; ++i) out << ", y_" << i;
  out << ", AU01_r\r\n";
  out << "5, 0, 0.2, 0.98, 1";
  for (int i = 0; i < 136; ++i) out << ", " << i;
  out << ", 1.5\r\n";
  out.close();
  const TrackingCsv csv = read_tracking_csv(dir / "foreign.csv");
  REQUIRE(csv.frames.size() == 1);
  CHECK(csv.coefficient_names == std::vector<std::string>{"AU01_r"});
  CHECK(csv.frames[0].frame == 5);
  CHECK(csv.frames[0].success);
  CHECK(csv.frames[0].shape(67, 0) == 67);
  CHECK(csv.frames[0].shape(0, 1) == 68);
  CHECK(csv.frames[0].scale == 0);
  CHECK(csv.frames[0].coefficients[0] == 1.5);
}
