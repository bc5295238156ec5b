// The Live Link Face CSV: its 63 columns, the Timecode, and a row.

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

TEST_CASE("the Timecode is HH:MM:SS:FF.fff at 30 frames per second, rounding carried") {
  CHECK(live_link_face_timecode(0.0) == "00:00:00:00.000");
  CHECK(live_link_face_timecode(1.0 / 30) == "00:00:00:01.000");
  CHECK(live_link_face_timecode(0.5) == "00:00:00:15.000");
  CHECK(live_link_face_timecode(0.04) == "00:00:00:01.200");  // 25 fps: frame 1 of 25 is 1.2 of 30
  CHECK(live_link_face_timecode(3723.5) == "01:02:03:15.000");
  CHECK(live_link_face_timecode(59.99999) == "00:01:00:00.000");
  CHECK(live_link_face_timecode(-1.0) == "00:00:00:00.000");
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
