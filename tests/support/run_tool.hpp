#pragma once
// Running the built command-line tools from the end-to-end tests (the test target defines
// FACETRACK_BIN_DIR, the folder of the built tools).

#include <sys/wait.h>

#include <catch2/catch.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "test_data.hpp"

namespace facetrack::testing {

struct ToolRun {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};

// Runs a shell command line and collects what it printed (stdout and stderr).
inline ToolRun run_shell(const std::string& command_line) {
  const std::string command = "(" + command_line + ") 2>&1 </dev/null";
  ToolRun result;
  FILE* pipe = popen((command + " 2>&1 </dev/null").c_str(), "r");
  REQUIRE(pipe);
  char buffer[4096];
  while (std::fgets(buffer, sizeof buffer, pipe)) result.output += buffer;
  const int status = pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

// Runs "<bin>/<command line>" through the shell and collects what it printed.
inline ToolRun run_tool(const std::string& command_line) {
  return run_shell(std::string(FACETRACK_BIN_DIR) + "/" + command_line);
}

// The same, run from `folder` with FACETRACK_DATA and FACETRACK_MODEL unset: as a user runs an
// installed tool from anywhere, without the shared data beside it.
inline ToolRun run_tool_in(const std::filesystem::path& folder, const std::string& command_line) {
  return run_shell("cd '" + folder.string() + "' && env -u FACETRACK_DATA -u FACETRACK_MODEL " +
                   std::string(FACETRACK_BIN_DIR) + "/" + command_line);
}

// Links the first `n` images of the shared fit split (and their .pts) into `dir`; false (and a
// skip message) without the shared data.
inline bool make_small_dataset(const std::filesystem::path& dir, int n) {
  const auto list = shared_data("data/300w-train-fit.txt");
  if (!list) return false;
  std::ifstream in(*list);
  std::string name;
  const auto folder = list->parent_path() / "300w-train";
  for (int i = 0; i < n && std::getline(in, name); ++i) {
    std::filesystem::create_symlink(folder / (name + ".pts"), dir / (name + ".pts"));
    std::filesystem::create_symlink(folder / (name + ".jpg"), dir / (name + ".jpg"));
  }
  return true;
}

}  // namespace facetrack::testing
