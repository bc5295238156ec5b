#pragma once
// Where the tests find ../shared, and small fixtures shared by several test files.

#include <filesystem>
#include <optional>
#include <string>

namespace facetrack::testing {

// $FACETRACK_DATA, else <source>/../shared; nullopt (and a Catch2 WARN naming what is missing)
// when it or `relative` below it does not exist, so the caller can skip the test.
std::optional<std::filesystem::path> shared_data(const std::string& relative = "");

// The whole content of a file ("" if it cannot be read).
std::string slurp(const std::filesystem::path& path);

// A fresh empty folder under the system temp dir, removed when the object dies.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

}  // namespace facetrack::testing

// Skips the rest of the test case (with a message) when the shared data is absent.
#define FACETRACK_REQUIRE_SHARED(var, relative)                     \
  const auto var##_opt = facetrack::testing::shared_data(relative); \
  if (!var##_opt) return;                                           \
  const std::filesystem::path var = *var##_opt
