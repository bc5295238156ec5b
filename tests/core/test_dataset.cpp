#include <catch2/catch.hpp>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "facetrack/core/dataset.hpp"
#include "facetrack/core/error.hpp"
#include "facetrack/core/landmarks.hpp"
#include "test_data.hpp"

using namespace facetrack;
using facetrack::testing::TempDir;

namespace {

// A 68-point markup with distinct points (read_pts refuses coinciding outer eye corners).
Shape2D distinct_points() {
  Shape2D shape(68, 2);
  for (int i = 0; i < 68; ++i) shape.row(i) << 10.0 + i, 5.0 + 0.5 * i;
  return shape;
}

void make_item(const TempDir& dir, const std::string& name, bool with_image = true) {
  write_pts(dir / (name + ".pts"), distinct_points());
  if (with_image) cv::imwrite((dir / (name + ".png")).string(), cv::Mat(20, 30, CV_8UC3, cv::Scalar(1, 2, 3)));
}

}  // namespace

TEST_CASE("a folder dataset pairs images with their pts, sorted") {
  TempDir dir;
  make_item(dir, "b");
  make_item(dir, "a");
  const Dataset d = load_dataset({dir.path()});
  REQUIRE(d.items.size() == 2);
  CHECK(d.items[0].name == "a");
  CHECK(d.items[0].image.type() == CV_8U);
  CHECK(d.items[0].image.size() == cv::Size(30, 20));
  CHECK(d.items[0].shape(0, 0) == Approx(10.0));
}

TEST_CASE("a list file selects names, with or without extension") {
  TempDir dir;
  make_item(dir, "a");
  make_item(dir, "b");
  make_item(dir, "c");
  std::ofstream(dir / "list.txt") << "# comment\nc.jpg\n\n a \n";
  DatasetOptions options{dir.path(), dir / "list.txt"};
  const Dataset d = load_dataset(options);
  REQUIRE(d.items.size() == 2);
  CHECK(d.items[0].name == "c");
  CHECK(d.items[1].name == "a");
}

TEST_CASE("bad items throw by default and are reported with skip_bad") {
  TempDir dir;
  make_item(dir, "good");
  make_item(dir, "noimage", false);
  std::ofstream(dir / "short.pts") << "1 2\n3 4\n";
  cv::imwrite((dir / "short.png").string(), cv::Mat::zeros(5, 5, CV_8U));
  std::ofstream(dir / "broken.pts") << "1 x\n";
  std::ofstream(dir / "broken.png") << "not a png";
  write_pts(dir / "unreadable.pts", distinct_points());
  std::ofstream(dir / "unreadable.jpg") << "garbage";

  CHECK_THROWS_AS(load_dataset({dir.path()}), Error);

  DatasetOptions options{dir.path()};
  options.skip_bad = true;
  const Dataset d = load_dataset(options);
  REQUIRE(d.items.size() == 1);
  CHECK(d.items[0].name == "good");
  REQUIRE(d.problems.size() == 4);
  std::string all;
  for (const auto& p : d.problems) all += p.reason + "\n";
  CHECK_THAT(all, Catch::Contains("broken.pts:1") && Catch::Contains("non-numeric"));
  CHECK_THAT(all, Catch::Contains("no image beside"));
  CHECK_THAT(all, Catch::Contains("expected 68 points, found 2"));
  CHECK_THAT(all, Catch::Contains("unreadable.jpg") && Catch::Contains("cannot decode"));
}

TEST_CASE("an empty or missing folder is an error") {
  TempDir dir;
  CHECK_THROWS_WITH(load_dataset({dir.path()}), Catch::Contains("no labelled images"));
  CHECK_THROWS_WITH(load_dataset({dir / "missing"}), Catch::Contains("not found"));
  CHECK_THROWS_WITH(load_dataset({dir.path(), dir / "nolist.txt"}), Catch::Contains("nolist.txt: list file not found"));
}

TEST_CASE("the shared dev split loads", "[shared]") {
  FACETRACK_REQUIRE_SHARED(root, "data");
  DatasetOptions options{root / "300w-train", root / "300w-train-dev.txt"};
  options.load_images = false;
  const Dataset d = load_dataset(options);
  CHECK(d.items.size() == 200);
  CHECK(d.problems.empty());
}
