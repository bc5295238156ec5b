#pragma once
// Writing output files safely: never a truncated file, never an input or a device destroyed.
//
// Every writer of the library and the tools writes to a temporary file beside the output and
// renames it onto the output once complete (the rename replaces the old file in one step). The
// temporary file is registered for interrupt_cleanup.hpp, so Ctrl-C, kill or a closed terminal
// leaves nothing behind, and is removed when the writer fails or is destroyed unfinished.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace facetrack {

// The file that writing `path` through a temporary name and a rename replaces: the target of a
// symbolic link (so that the link stays a link), else `path` itself. Throws Error when that
// file's folder does not exist, or when it exists and is not a regular file (a folder, a device,
// a pipe), which the rename would destroy, or is read-only (no write permission for anyone:
// root could replace it, but its owner meant it to be kept, like the shared data).
std::filesystem::path output_file(const std::filesystem::path& path);

// A temporary file "<output>.tmp-<random>" beside output_file(path), registered for the
// interrupt cleanup. commit() renames it onto the output; destroying it uncommitted removes it.
// The caller writes the temporary file (temporary()) and closes it before commit().
class TemporaryOutput {
 public:
  // Throws Error as output_file() does.
  explicit TemporaryOutput(std::filesystem::path path);
  ~TemporaryOutput();
  TemporaryOutput(const TemporaryOutput&) = delete;
  TemporaryOutput& operator=(const TemporaryOutput&) = delete;

  const std::filesystem::path& path() const { return path_; }            // as given
  const std::filesystem::path& temporary() const { return temporary_; }  // what to write
  // Renames the temporary file onto the output. Throws Error (naming path()) when the rename
  // fails; the temporary file is then removed.
  void commit();
  // Removes the temporary file now (a failed write), and throws Error("<path>: <what>").
  [[noreturn]] void fail(const std::string& what);

 private:
  std::filesystem::path path_, target_, temporary_;
  bool done_ = false;
};

// Writes `bytes` to output_file(path) through a TemporaryOutput, so that a failure never leaves
// a truncated file or clobbers an existing one. Throws Error.
void write_file_atomically(const std::filesystem::path& path, const std::vector<std::uint8_t>& bytes);
void write_file_atomically(const std::filesystem::path& path, const std::string& text);

}  // namespace facetrack
