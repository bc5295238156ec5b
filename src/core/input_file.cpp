#include "facetrack/core/input_file.hpp"

#include <fstream>
#include <sstream>

#include "facetrack/core/error.hpp"
#include "facetrack/core/file_error.hpp"

namespace fs = std::filesystem;

namespace facetrack {

void require_regular_file(const fs::path& path, const std::string& what) {
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (!fs::exists(status)) throw Error(path.string() + ": " + what + " not found");
  if (fs::is_directory(status)) throw Error(path.string() + ": " + what + " is a folder, not a file");
  if (!fs::is_regular_file(status))
    throw Error(path.string() + ": " + what + " is not a regular file (a device or a pipe is never read)");
}

std::vector<std::uint8_t> read_file_bytes(const fs::path& path, const std::string& what, std::uintmax_t max_bytes) {
  require_regular_file(path, what);
  std::error_code ec;
  const std::uintmax_t size = fs::file_size(path, ec);
  if (ec) throw Error(path.string() + ": cannot read " + what + " (" + ec.message() + ")");
  if (size > max_bytes)
    throw Error(path.string() + ": " + what + " is " + std::to_string(size) + " bytes, more than the limit of " +
                std::to_string(max_bytes));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path.string() + ": cannot open " + what + " (permission denied?)");
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(size));
  in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (static_cast<std::uintmax_t>(in.gcount()) != size)
    throw Error(path.string() + ": cannot read " + what + " (it changed while being read)");
  return bytes;
}

namespace {

// Skips a UTF-8 byte order mark at the start of `in` (some Windows editors write one).
void skip_byte_order_mark(std::istream& in) {
  char start[3] = {};
  in.read(start, 3);
  const bool mark = in.gcount() == 3 && start[0] == '\xef' && start[1] == '\xbb' && start[2] == '\xbf';
  if (mark) return;
  in.clear();
  in.seekg(0);
}

}  // namespace

TextLines::TextLines(std::unique_ptr<std::istream> in, fs::path source)
    : in_(std::move(in)), source_(std::move(source)) {
  skip_byte_order_mark(*in_);
}

TextLines::TextLines(const fs::path& path, const std::string& what) : source_(path) {
  require_regular_file(path, what);
  auto file = std::make_unique<std::ifstream>(path, std::ios::binary);
  if (!*file) throw_file_error(path, 0, "cannot open " + what + " (permission denied?)");
  in_ = std::move(file);
  skip_byte_order_mark(*in_);
}

TextLines TextLines::from_text(std::string text, fs::path source) {
  return TextLines(std::make_unique<std::istringstream>(std::move(text), std::ios::binary), std::move(source));
}

TextLines::~TextLines() = default;
TextLines::TextLines(TextLines&&) noexcept = default;
TextLines& TextLines::operator=(TextLines&&) noexcept = default;

bool TextLines::next(std::string& line) {
  line.clear();
  std::streambuf* buffer = in_->rdbuf();
  for (bool any = false;; any = true) {
    const int c = buffer->sbumpc();
    if (c == std::char_traits<char>::eof()) {
      if (!any) return false;
      break;
    }
    if (c == '\n') break;
    if (c == '\r') {
      if (buffer->sgetc() == '\n') buffer->sbumpc();
      break;
    }
    if (line.size() >= kMaxTextLineBytes)
      throw_file_error(source_, line_number_ + 1,
                       "line longer than " + std::to_string(kMaxTextLineBytes) + " bytes (not a text file?)");
    line.push_back(static_cast<char>(c));
  }
  ++line_number_;
  return true;
}

void TextLines::fail(const std::string& what) const {
  throw_file_error(source_, line_number_, what);
}

}  // namespace facetrack
