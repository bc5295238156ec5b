// The tools' checks of their output paths (apps/common): an output never replaces an input or
// another output, whatever the spelling of the path, and never a folder, a device or a pipe.

#include <sys/stat.h>

#include <catch2/catch.hpp>
#include <fstream>

#include "app_common.hpp"
#include "facetrack/core/error.hpp"
#include "facetrack/core/model_file.hpp"
#include "facetrack/models/shape_model.hpp"
#include "facetrack/retarget/animation_prior.hpp"
#include "test_data.hpp"

using namespace facetrack;
using namespace facetrack::testing;
using facetrack::apps::check_outputs;

TEST_CASE("check_outputs: an output may not be an input or another output, by any name") {
  TempDir dir;
  std::ofstream(dir / "in.csv") << "x";
  std::filesystem::create_directories(dir / "sub");
  std::filesystem::create_symlink(dir / "in.csv", dir / "link.csv");
  const std::vector<apps::NamedFile> inputs{{"--landmarks", dir / "in.csv"}, {"--prior", {}}};

  CHECK_NOTHROW(check_outputs(inputs, {{"--csv", dir / "out.csv"}, {"--render", dir / "out.mp4"}, {"--gltf", {}}}));
  CHECK_THROWS_WITH(check_outputs(inputs, {{"--csv", dir / "in.csv"}}),
                    Catch::Contains("--csv would write over an input (--landmarks"));
  CHECK_THROWS_WITH(check_outputs(inputs, {{"--csv", dir / "sub" / ".." / "in.csv"}}),
                    Catch::Contains("over an input"));
  CHECK_THROWS_WITH(check_outputs(inputs, {{"--csv", dir / "link.csv"}}), Catch::Contains("over an input"));
  CHECK_THROWS_WITH(check_outputs(inputs, {{"--csv", dir / "o"}, {"--render", dir / "sub" / ".." / "o"}}),
                    Catch::Contains("--render would write over another output (--csv"));
  CHECK_THROWS_WITH(check_outputs(inputs, {{"--csv", dir / "sub"}}), Catch::Contains("it is a folder"));
  CHECK_THROWS_WITH(check_outputs(inputs, {{"--csv", dir / "none" / "o.csv"}}),
                    Catch::Contains("folder does not exist"));
  REQUIRE(mkfifo((dir / "fifo").c_str(), 0600) == 0);
  CHECK_THROWS_WITH(check_outputs(inputs, {{"--csv", dir / "fifo"}}), Catch::Contains("not a regular file"));
  CHECK(slurp(dir / "in.csv") == "x");
}

TEST_CASE("check_model_output: only a model of the same kind, or a new file, may be written") {
  TempDir dir;
  CHECK_NOTHROW(apps::check_model_output(dir / "new.ftm", ShapeModel::kSectionTag));
  std::ofstream(dir / "notes.txt") << "mine";
  CHECK_THROWS_WITH(apps::check_model_output(dir / "notes.txt", ShapeModel::kSectionTag),
                    Catch::Contains("not a facetrack model"));
  ModelFile prior;
  ByteWriter payload;
  payload.i32(1);
  prior.add(AnimationPrior::kSectionTag, 1, payload);
  prior.save(dir / "prior.ftm");
  CHECK_NOTHROW(apps::check_model_output(dir / "prior.ftm", AnimationPrior::kSectionTag));
  CHECK_THROWS_WITH(apps::check_model_output(dir / "prior.ftm", ShapeModel::kSectionTag),
                    Catch::Contains("another kind of facetrack model (no SHAP section)"));
}

TEST_CASE("check_outputs: a read-only file is kept, and an avatar's side files count as its inputs") {
  TempDir dir;
  std::ofstream(dir / "kept.csv") << "x";
  std::filesystem::permissions(dir / "kept.csv", std::filesystem::perms::owner_read |
                                                     std::filesystem::perms::group_read |
                                                     std::filesystem::perms::others_read);
  CHECK_THROWS_WITH(check_outputs({}, {{"--csv", dir / "kept.csv"}}), Catch::Contains("the file is read-only"));
  std::filesystem::create_directories(dir / "avatar");
  std::ofstream(dir / "avatar" / "face.glb") << "glb";
  std::ofstream(dir / "avatar" / "landmarks_ibug68.txt") << "1 2 3";
  const auto inputs = apps::avatar_inputs("--avatar", dir / "avatar" / "face.glb");
  CHECK_THROWS_WITH(check_outputs(inputs, {{"--csv", dir / "avatar" / "landmarks_ibug68.txt"}}),
                    Catch::Contains("--csv would write over an input (--avatar"));
  CHECK_NOTHROW(check_outputs(inputs, {{"--csv", dir / "avatar" / "new.csv"}}));
}
