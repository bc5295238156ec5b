#include "test_data.hpp"

#include <catch2/catch.hpp>
#include <cstdlib>
#include <fstream>
#include <random>

namespace fs = std::filesystem;

namespace facetrack::testing {

std::optional<fs::path> shared_data(const std::string& relative) {
  const char* env = std::getenv("FACETRACK_DATA");
  const fs::path root = env && *env ? fs::path(env) : fs::path(FACETRACK_SOURCE_DIR) / ".." / "shared";
  const fs::path wanted = relative.empty() ? root : root / relative;
  std::error_code ec;
  if (!fs::exists(wanted, ec)) {
    WARN("SKIPPED: shared data not found at " << wanted.string() << " (set FACETRACK_DATA)");
    return std::nullopt;
  }
  return wanted;
}

std::string slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TempDir::TempDir() {
  std::random_device entropy;
  path_ = fs::temp_directory_path() / ("facetrack-test-" + std::to_string(entropy()) + std::to_string(entropy()));
  fs::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ec;
  fs::remove_all(path_, ec);
}

}  // namespace facetrack::testing
