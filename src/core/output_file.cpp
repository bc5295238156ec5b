#include "facetrack/core/output_file.hpp"

#include <fstream>
#include <random>

#include "facetrack/core/error.hpp"
#include "facetrack/core/interrupt_cleanup.hpp"

namespace fs = std::filesystem;

namespace facetrack {

fs::path output_file(const fs::path& path) {
  std::error_code ec;
  fs::path target = path;
  if (fs::is_symlink(fs::symlink_status(path, ec))) {
    target = fs::weakly_canonical(path, ec);  // the whole chain of links
    if (ec) throw Error(path.string() + ": cannot write (cannot follow the symbolic link)");
  }
  const fs::path folder = target.has_parent_path() ? target.parent_path() : fs::path(".");
  if (!fs::is_directory(folder, ec))
    throw Error(path.string() + (fs::exists(folder, ec)
                                     ? ": cannot write (" + folder.string() + " is a file, not a folder)"
                                     : std::string(": cannot write (folder does not exist)")));
  const fs::file_status status = fs::status(target, ec);
  if (fs::is_directory(status)) throw Error(path.string() + ": cannot write (it is a folder)");
  if (fs::exists(status) && !fs::is_regular_file(status))
    throw Error(path.string() + ": cannot write (not a regular file, e.g. a device or a pipe)");
  constexpr fs::perms kAnyWrite = fs::perms::owner_write | fs::perms::group_write | fs::perms::others_write;
  if (fs::exists(status) && (status.permissions() & kAnyWrite) == fs::perms::none)
    throw Error(path.string() + ": cannot write (the file is read-only)");
  return target;
}

TemporaryOutput::TemporaryOutput(fs::path path) : path_(std::move(path)), target_(output_file(path_)) {
  std::random_device entropy;
  temporary_ = target_;
  temporary_ += ".tmp-" + std::to_string(entropy());
  register_temporary_file(temporary_);
}

TemporaryOutput::~TemporaryOutput() {
  if (!done_) {
    std::error_code ec;
    fs::remove(temporary_, ec);
  }
  unregister_temporary_file(temporary_);
}

void TemporaryOutput::commit() {
  std::error_code ec;
  fs::rename(temporary_, target_, ec);
  if (ec) fail("cannot replace file: " + ec.message());
  done_ = true;
}

void TemporaryOutput::fail(const std::string& what) {
  std::error_code ec;
  fs::remove(temporary_, ec);
  done_ = true;
  throw Error(path_.string() + ": " + what);
}

void write_file_atomically(const fs::path& path, const std::vector<std::uint8_t>& bytes) {
  TemporaryOutput output(path);
  {
    std::ofstream out(output.temporary(), std::ios::binary | std::ios::trunc);
    if (!out) output.fail("cannot write (permission denied or read-only folder)");
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) output.fail("write failed (disk full?)");
  }
  output.commit();
}

void write_file_atomically(const fs::path& path, const std::string& text) {
  write_file_atomically(path, std::vector<std::uint8_t>(text.begin(), text.end()));
}

}  // namespace facetrack
