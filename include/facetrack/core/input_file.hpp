#pragma once
// Reading input files safely: only regular files, within a size limit, and text whatever its
// line ends.
//
// A device such as /dev/zero or a named pipe (FIFO) would be read forever, and a folder is not
// a file, so every reader checks require_regular_file() before it opens anything. The limits
// (docs/architecture.md, "Bad input and limits") turn an absurd input into an Error instead of an exhausted
// memory.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <istream>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace facetrack {

// The largest binary file the library reads whole (a model file, a .glb, a glTF buffer): 1 GiB.
constexpr std::uintmax_t kMaxInputFileBytes = std::uintmax_t{1} << 30;
// The longest line a text reader takes (a tracking CSV row is some 2 KB): 1 MiB.
constexpr std::size_t kMaxTextLineBytes = std::size_t{1} << 20;

// Throws Error ("<path>: <what> is a folder" / "is not a regular file" / "not found") unless
// `path` is a regular file (or a link to one): a device such as /dev/zero or a pipe would be
// read forever.
void require_regular_file(const std::filesystem::path& path, const std::string& what);

// The bytes of a regular file (require_regular_file) of at most `max_bytes`. Throws Error
// naming the file when it is larger ("<path>: <what> is N bytes, more than the limit of M") or
// cannot be read.
std::vector<std::uint8_t> read_file_bytes(const std::filesystem::path& path, const std::string& what,
                                          std::uintmax_t max_bytes = kMaxInputFileBytes);

// The lines of a text file, read one by one (a long file is not held in memory). A UTF-8 byte
// order mark at the start is skipped, and a line ends at LF, CR LF or a lone CR (old Mac
// files), so files from any editor read the same. Errors name "<source>:<line>".
class TextLines {
 public:
  // Opens a regular file (require_regular_file); throws Error naming it.
  TextLines(const std::filesystem::path& path, const std::string& what);
  // Reads `text` as the content of a file named `source` (for messages).
  static TextLines from_text(std::string text, std::filesystem::path source);
  ~TextLines();
  TextLines(TextLines&&) noexcept;
  TextLines& operator=(TextLines&&) noexcept;

  // The next line, without its line end; false at the end of the file. Throws Error for a line
  // longer than kMaxTextLineBytes (not a text file of ours, e.g. a binary file).
  bool next(std::string& line);
  // The 1-based number of the line next() returned last (0 before the first).
  std::size_t line_number() const { return line_number_; }
  const std::filesystem::path& source() const { return source_; }
  // Throws Error("<source>:<line_number()>: <what>").
  [[noreturn]] void fail(const std::string& what) const;

 private:
  TextLines(std::unique_ptr<std::istream> in, std::filesystem::path source);
  std::unique_ptr<std::istream> in_;
  std::filesystem::path source_;
  std::size_t line_number_ = 0;
};

}  // namespace facetrack
