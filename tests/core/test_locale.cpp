// Issue 20: a host program that calls setlocale(LC_ALL, "") (or sets the C++ global locale) in a
// comma-decimal locale must still write files that read back, and the same files as under "C".

#include <catch2/catch.hpp>
#include <clocale>
#include <locale>

#include "facetrack/core/landmarks.hpp"
#include "facetrack/core/results_csv.hpp"
#include "facetrack/core/tracking_csv.hpp"
#include "test_data.hpp"

using namespace facetrack;
using facetrack::testing::slurp;
using facetrack::testing::TempDir;
namespace fs = std::filesystem;

namespace {

// Switches the C and the C++ global locale to the first comma-decimal locale installed, and back
// to "C" when destroyed.
class CommaDecimalLocale {
 public:
  CommaDecimalLocale() {
    for (const char* name : {"de_DE.UTF-8", "de_DE.utf8", "fr_FR.UTF-8", "fr_FR.utf8"}) {
      if (!std::setlocale(LC_ALL, name)) continue;
      if (std::localeconv()->decimal_point == std::string(",")) {
        name_ = name;
        std::locale::global(std::locale(name));
        return;
      }
    }
    std::setlocale(LC_ALL, "C");
  }
  ~CommaDecimalLocale() {
    std::setlocale(LC_ALL, "C");
    std::locale::global(std::locale::classic());
  }
  CommaDecimalLocale(const CommaDecimalLocale&) = delete;
  CommaDecimalLocale& operator=(const CommaDecimalLocale&) = delete;
  const std::string& name() const { return name_; }

 private:
  std::string name_;
};

Shape2D sample_shape() {
  Shape2D shape(68, 2);
  for (int i = 0; i < 68; ++i) shape.row(i) << 100.125 + 1.5 * i, 50.75 - 0.25 * i;
  return shape;
}

TrackingCsv sample_tracking() {
  TrackingCsv csv;
  csv.coefficient_names = {"jawOpen", "eyeBlinkLeft"};
  for (int t = 0; t < 3; ++t) {
    FrameResult frame;
    frame.frame = t;
    frame.timestamp = t / 30.0;
    frame.success = t != 1;
    frame.confidence = 0.8125;
    if (frame.success) {
      frame.shape = sample_shape();
      frame.rotation = Eigen::Vector3d(0.125, -0.5, 0.03125);
      frame.scale = 3.75;
      frame.translation = Eigen::Vector2d(160.5, 120.25);
      frame.coefficients = {0.5, 0.0625};
    }
    csv.frames.push_back(frame);
  }
  return csv;
}

// Writes every text file facetrack writes into `dir`.
void write_all(const fs::path& dir) {
  write_tracking_csv(dir / "t.csv", sample_tracking());
  write_image_results_csv(dir / "r.csv", {{"a,b.jpg", true, 0.5, sample_shape()}, {"c.jpg", false, 0.0, {}}});
  write_pts(dir / "p.pts", sample_shape());
}

}  // namespace

TEST_CASE("files written and read under a comma-decimal locale are those of the C locale, and read back") {
  TempDir c_dir, comma_dir;
  write_all(c_dir.path());
  const CommaDecimalLocale locale;
  if (locale.name().empty()) {
    WARN("no comma-decimal locale (de_DE.UTF-8 or fr_FR.UTF-8) is installed; scripts/install-deps.sh makes one");
    return;
  }
  INFO("locale " << locale.name());
  char formatted[16];
  std::snprintf(formatted, sizeof formatted, "%.1f", 0.5);
  REQUIRE(std::string(formatted) == "0,5");  // the locale is in force for printf
  write_all(comma_dir.path());
  for (const char* name : {"t.csv", "r.csv", "p.pts"}) {
    INFO(name);
    CHECK(slurp(comma_dir / name) == slurp(c_dir / name));
  }
  const TrackingCsv back = read_tracking_csv(comma_dir / "t.csv");
  REQUIRE(back.frames.size() == 3);
  CHECK(back.frames[2].timestamp == Approx(2 / 30.0).margin(1e-6));
  CHECK(back.frames[2].shape == sample_shape());
  CHECK(back.frames[2].coefficients == std::vector<double>{0.5, 0.0625});
  CHECK(back.frames[2].scale == 3.75);
  const std::vector<ImageResult> results = read_image_results_csv(comma_dir / "r.csv");
  REQUIRE(results.size() == 2);
  CHECK(results[0].file == "a,b.jpg");
  CHECK(results[0].shape == sample_shape());
  CHECK(read_pts(comma_dir / "p.pts") == sample_shape());
}
