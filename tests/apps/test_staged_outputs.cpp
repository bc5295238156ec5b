// A run's outputs committed together (apps/common/staged_outputs.hpp): all of them replace their
// old files, or none does.

#include <catch2/catch.hpp>
#include <fstream>

#include "facetrack/core/error.hpp"
#include "staged_outputs.hpp"
#include "test_data.hpp"

using namespace facetrack;
using namespace facetrack::testing;
namespace fs = std::filesystem;

namespace {

std::vector<std::string> names_in(const fs::path& folder) {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(folder)) names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

}  // namespace

TEST_CASE("staged outputs replace their files together on commit") {
  TempDir dir;
  std::ofstream(dir / "a.csv") << "old a";
  {
    apps::StagedOutputs staged;
    const fs::path a = staged.stage(dir / "a.csv"), b = staged.stage(dir / "b.mp4");
    CHECK(a.parent_path() == dir.path());
    CHECK(a.filename().string().front() == '.');  // hidden beside its output
    CHECK(b.extension() == ".mp4");               // the extension still tells the format
    std::ofstream(a) << "new a";
    std::ofstream(b) << "new b";
    CHECK(slurp(dir / "a.csv") == "old a");  // nothing is replaced before the commit
    staged.commit();
  }
  CHECK(slurp(dir / "a.csv") == "new a");
  CHECK(slurp(dir / "b.mp4") == "new b");
  CHECK(names_in(dir.path()) == std::vector<std::string>{"a.csv", "b.mp4"});
}

TEST_CASE("staged outputs of a failed run replace nothing and leave nothing behind") {
  TempDir dir;
  std::ofstream(dir / "a.csv") << "old a";
  SECTION("a run that stops before the commit") {
    {
      apps::StagedOutputs staged;
      std::ofstream(staged.stage(dir / "a.csv")) << "new a";
      std::ofstream(staged.stage(dir / "b.glb")) << "new b";
    }
    CHECK(names_in(dir.path()) == std::vector<std::string>{"a.csv"});
  }
  SECTION("an output whose writer failed: the commit refuses before any rename") {
    apps::StagedOutputs staged;
    std::ofstream(staged.stage(dir / "a.csv")) << "new a";
    staged.stage(dir / "b.glb");  // never written
    CHECK_THROWS_WITH(staged.commit(), Catch::Contains("b.glb: was not written"));
  }
  SECTION("a rename that fails: the outputs already renamed get their old files back") {
    apps::StagedOutputs staged;
    std::ofstream(staged.stage(dir / "a.csv")) << "new a";
    std::ofstream(staged.stage(dir / "new.csv")) << "new";
    std::ofstream(staged.stage(dir / "c.csv")) << "new c";
    // c.csv became a folder with a file in it after the checks: the rename onto it fails.
    fs::create_directories(dir / "c.csv" / "inside");
    CHECK_THROWS_WITH(staged.commit(), Catch::Contains("c.csv: cannot replace the file"));
    CHECK(slurp(dir / "a.csv") == "old a");
    CHECK_FALSE(fs::exists(dir / "new.csv"));  // it did not exist before
  }
  CHECK(slurp(dir / "a.csv") == "old a");
  for (const std::string& name : names_in(dir.path())) CHECK(name.front() != '.');
}

TEST_CASE("staging refuses what facetrack::output_file refuses") {
  TempDir dir;
  apps::StagedOutputs staged;
  CHECK_THROWS_AS(staged.stage(dir / "no" / "such" / "folder.csv"), Error);
  fs::create_directories(dir / "folder");
  CHECK_THROWS_AS(staged.stage(dir / "folder"), Error);
}
