#pragma once
// What every harness shares (fuzz/README.md): the readers take paths, so each input is written
// to a file in a private temporary folder (on tmpfs when there is one) and read back through the
// same function the tools call.
//
// A reader's facetrack::Error is the expected answer to bad input. Anything else escaping a
// reader (std::logic_error from a FACETRACK_CHECK, std::bad_alloc, an OpenCV exception) is a
// bug, and is left uncaught: libFuzzer reports it as a crash, with the input that caused it.

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "facetrack/core/error.hpp"

namespace facetrack::fuzz {

// The harness's folder, made once per process and removed at exit.
inline const std::filesystem::path& work_folder() {
  static const std::filesystem::path folder = [] {
    const char* shm = "/dev/shm";
    std::string pattern = std::string(std::filesystem::is_directory(shm) ? shm : "/tmp") + "/facetrack-fuzz-XXXXXX";
    if (!::mkdtemp(pattern.data())) std::abort();
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(work_folder(), ec);
    });
    return std::filesystem::path(pattern);
  }();
  return folder;
}

// Writes `size` bytes to <work folder>/<name> and returns its path.
inline std::filesystem::path write_input(const std::string& name, const void* data, std::size_t size) {
  const std::filesystem::path path = work_folder() / name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(static_cast<const char*>(data), static_cast<std::streamsize>(size));
  out.close();
  if (!out) std::abort();
  return path;
}

inline std::filesystem::path write_input(const std::string& name, const std::string& text) {
  return write_input(name, text.data(), text.size());
}

// Runs `read`, taking a facetrack::Error as the reader's answer to bad input.
template <typename Read>
void expect_error_or_success(Read&& read) {
  try {
    read();
  } catch (const Error&) {
  }
}

}  // namespace facetrack::fuzz
