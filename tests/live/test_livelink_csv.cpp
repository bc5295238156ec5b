// The Live Link Face CSV: its 63 columns, the Timecode, and a row.

#include <array>
#include <catch2/catch.hpp>
#include <fstream>
#include <sstream>

#include "facetrack/live/livelink_csv.hpp"
#include "test_data.hpp"

using namespace facetrack;
using namespace facetrack::testing;

namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> fields;
  std::stringstream in(line);
  for (std::string field; std::getline(in, field, ',');) fields.push_back(field);
  return fields;
}

}  // namespace

TEST_CASE("the header is the app's: Timecode, BlendShapeCount, 52 shapes, 9 rotations") {
  const auto columns = split(live_link_face_header());
  REQUIRE(columns.size() == 63);
  CHECK(columns[0] == "Timecode");
  CHECK(columns[1] == "BlendShapeCount");
  CHECK(columns[2] == "EyeBlinkLeft");
  CHECK(columns[16] == "JawForward");
  CHECK(columns[17] == "JawRight");
  CHECK(columns[19] == "JawOpen");
  CHECK(columns[53] == "TongueOut");
  CHECK(columns[54] == "HeadYaw");
  CHECK(columns[62] == "RightEyeRoll");
}

TEST_CASE("the Timecode is HH:MM:SS:FF.fff at 60 frames per second, rounding carried") {
  CHECK(live_link_face_timecode(0.0) == "00:00:00:00.000");
  CHECK(live_link_face_timecode(1.0 / 60) == "00:00:00:01.000");
  CHECK(live_link_face_timecode(0.5) == "00:00:00:30.000");
  CHECK(live_link_face_timecode(0.04) == "00:00:00:02.400");  // 25 fps: frame 1 of 25 is 2.4 of 60
  CHECK(live_link_face_timecode(3723.5) == "01:02:03:30.000");
  CHECK(live_link_face_timecode(59.999999) == "00:01:00:00.000");
  CHECK(live_link_face_timecode(-1.0) == "00:00:00:00.000");
}

namespace {

// The seconds Unreal's LiveLinkFaceImporter reads from a take's Timecodes
// (LiveLinkFaceImporterFactory.cpp): hours, minutes and seconds, plus FF.fff / rate, the rate
// 60 in the older importer and, in the newer, 60 when some FF exceeds 30 and 30 otherwise.
std::vector<double> importer_seconds(const std::vector<std::string>& timecodes, bool infers_rate) {
  std::vector<std::array<double, 4>> parts;
  double rate = infers_rate ? 30 : 60;
  for (const auto& timecode : timecodes) {
    std::array<double, 4> part{};
    std::stringstream in(timecode);
    std::string token;
    for (double& p : part) {
      std::getline(in, token, ':');
      p = std::stod(token);
    }
    if (infers_rate && part[3] > 30) rate = 60;
    parts.push_back(part);
  }
  std::vector<double> seconds;
  for (const auto& p : parts) seconds.push_back(p[0] * 3600 + p[1] * 60 + p[2] + p[3] / rate);
  return seconds;
}

}  // namespace

TEST_CASE("the Timecodes of a take read back as its times in both versions of Unreal's importer") {
  for (const double fps : {24.0, 25.0, 30.0, 29.97, 60.0}) {
    std::vector<std::string> timecodes;
    std::vector<double> times;
    for (int i = 0; i < static_cast<int>(2.5 * fps); ++i) {  // 2.5 s, over a minute boundary too
      times.push_back(58.0 + i / fps);
      timecodes.push_back(live_link_face_timecode(times.back()));
    }
    for (const bool infers_rate : {false, true}) {
      const std::vector<double> read = importer_seconds(timecodes, infers_rate);
      for (std::size_t i = 0; i < times.size(); ++i) {
        INFO(fps << " fps, " << timecodes[i] << (infers_rate ? ", inferred rate" : ", rate 60"));
        CHECK(read[i] == Approx(times[i]).margin(1e-4));
      }
    }
  }
}

TEST_CASE("a row maps the avatar's names onto the app's columns, 0 for the others") {
  TempDir dir;
  LiveLinkCsvWriter writer(dir / "take.csv", {"jawOpen", "eyeBlinkLeft", "notArkit"});
  CHECK(writer.columns() == std::vector<int>{17, 0, -1});
  LiveFace face;
  face.time = 2.0;
  face.values = {0.625, 0.125, 0.9};
  face.head = head_rotation_in_face_axes({0.1, 0.2, 0.05});
  writer.write(face);
  writer.close();
  std::ifstream in(dir / "take.csv");
  std::string header, row;
  std::getline(in, header);
  std::getline(in, row);
  CHECK(header == live_link_face_header());
  const auto fields = split(row);
  REQUIRE(fields.size() == 63);
  CHECK(fields[0] == "00:00:02:00.000");
  CHECK(fields[1] == "61");
  CHECK(std::stod(fields[2]) == Approx(0.125));   // EyeBlinkLeft
  CHECK(std::stod(fields[19]) == Approx(0.625));  // JawOpen
  CHECK(std::stod(fields[3]) == 0.0);
  // Head: yaw = -ry, pitch = rx, roll = -rz of the camera-axes angles.
  CHECK(std::stod(fields[54]) == Approx(-0.2).margin(1e-7));
  CHECK(std::stod(fields[55]) == Approx(0.1).margin(1e-7));
  CHECK(std::stod(fields[56]) == Approx(-0.05).margin(1e-7));
  for (int k = 57; k < 63; ++k) CHECK(std::stod(fields[static_cast<std::size_t>(k)]) == 0.0);
}

TEST_CASE("an unclosed writer leaves no file") {
  TempDir dir;
  { LiveLinkCsvWriter writer(dir / "take.csv", {"jawOpen"}); }
  CHECK_FALSE(std::filesystem::exists(dir / "take.csv"));
  CHECK(std::filesystem::is_empty(dir.path()));
}
