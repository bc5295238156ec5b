// Safe file input and output (input_file, output_file, file_error, error): printable messages,
// text lines from any editor, regular files only, size limits, temporary outputs.

#include <sys/stat.h>

#include <catch2/catch.hpp>
#include <fstream>

#include "facetrack/core/error.hpp"
#include "facetrack/core/file_error.hpp"
#include "facetrack/core/input_file.hpp"
#include "facetrack/core/output_file.hpp"
#include "test_data.hpp"

using namespace facetrack;
using facetrack::testing::slurp;
using facetrack::testing::TempDir;
namespace fs = std::filesystem;

namespace {

std::vector<std::string> lines_of(const std::string& text) {
  TextLines lines = TextLines::from_text(text, "t.txt");
  std::vector<std::string> out;
  for (std::string line; lines.next(line);) out.push_back(line);
  return out;
}

}  // namespace

TEST_CASE("printable: control bytes and invalid UTF-8 are escaped, valid UTF-8 is kept") {
  CHECK(printable("plain text") == "plain text");
  CHECK(printable(std::string("\xb0\v\x12\0", 4)) == "\\xb0\\x0b\\x12\\x00");
  CHECK(printable("tab\there\nnext") == "tab\\x09here\\x0anext");
  CHECK(printable("caf\xc3\xa9 \xe2\x82\xac \xf0\x9f\x99\x82") == "caf\xc3\xa9 \xe2\x82\xac \xf0\x9f\x99\x82");
  CHECK(printable("\xc3") == "\\xc3");                    // cut off
  CHECK(printable("\xc0\xaf") == "\\xc0\\xaf");           // overlong '/'
  CHECK(printable("\xed\xa0\x80") == "\\xed\\xa0\\x80");  // a surrogate
  CHECK(printable("\x7f") == "\\x7f");
  CHECK(printable(std::string(300, 'a')) == std::string(200, 'a') + "...");
  CHECK(in_quotes("abc") == "'abc'");
  CHECK(in_quotes(std::string(50, 'x')) == "'" + std::string(40, 'x') + "...'");
}

TEST_CASE("Error: what() is one printable line with all of the message, even after a NUL") {
  const Error error("model.ftm: truncated model file (section " + std::string("\xb0\v\x12\0", 4) + " claims 9 bytes)");
  CHECK(std::string(error.what()) == "model.ftm: truncated model file (section \\xb0\\x0b\\x12\\x00 claims 9 bytes)");
  CHECK(std::string(Error("a\nb").what()) == "a\\x0ab");
  CHECK(std::string(Error("already \\x00 escaped").what()) == "already \\x00 escaped");
}

TEST_CASE("TextLines: LF, CR LF and lone CR end a line; a byte order mark is skipped") {
  const std::vector<std::string> expected{"one", "two", "", "four"};
  CHECK(lines_of("one\ntwo\n\nfour\n") == expected);
  CHECK(lines_of("one\r\ntwo\r\n\r\nfour") == expected);
  CHECK(lines_of("one\rtwo\r\rfour\r") == expected);
  CHECK(lines_of("\xef\xbb\xbfone\ntwo\n\nfour") == expected);
  CHECK(lines_of("\xef\xbb") == std::vector<std::string>{"\xef\xbb"});  // not a whole mark
  CHECK(lines_of("").empty());
  TextLines lines = TextLines::from_text("a\nb\n", "t.txt");
  std::string line;
  REQUIRE(lines.next(line));
  REQUIRE(lines.next(line));
  CHECK(lines.line_number() == 2);
  CHECK_THROWS_WITH(lines.fail("bad"), "t.txt:2: bad");
}

TEST_CASE("TextLines: a line longer than the limit is refused, not read into memory") {
  CHECK_THROWS_WITH(lines_of("ok\n" + std::string(kMaxTextLineBytes + 1, 'x')),
                    Catch::Contains("t.txt:2: line longer than"));
  CHECK(lines_of(std::string(kMaxTextLineBytes, 'x')).size() == 1);
}

TEST_CASE("input files: folders, devices and pipes are refused at once; sizes are limited") {
  TempDir dir;
  REQUIRE(::mkfifo((dir / "fifo").c_str(), 0600) == 0);
  fs::create_directory(dir / "folder");
  std::ofstream(dir / "small.bin") << "12345";
  for (const fs::path& path : {dir / "fifo", fs::path("/dev/zero")}) {
    CHECK_THROWS_WITH(read_file_bytes(path, "model file"), Catch::Contains("not a regular file"));
    CHECK_THROWS_WITH(TextLines(path, "landmark file"), Catch::Contains("landmark file is not a regular file"));
  }
  CHECK_THROWS_WITH(read_file_bytes(dir / "folder", "buffer"), Catch::Contains("buffer is a folder"));
  CHECK_THROWS_WITH(read_file_bytes(dir / "none", "buffer"), Catch::Contains("none: buffer not found"));
  CHECK(read_file_bytes(dir / "small.bin", "buffer").size() == 5);
  CHECK_THROWS_WITH(read_file_bytes(dir / "small.bin", "buffer", 4),
                    Catch::Contains("small.bin: buffer is 5 bytes, more than the limit of 4"));
}

TEST_CASE("TemporaryOutput: committed it replaces the output, dropped or failed it leaves nothing") {
  TempDir dir;
  std::ofstream(dir / "out.txt") << "old";
  {
    TemporaryOutput output(dir / "out.txt");
    std::ofstream(output.temporary()) << "new";
    CHECK(slurp(dir / "out.txt") == "old");
  }
  CHECK(slurp(dir / "out.txt") == "old");
  {
    TemporaryOutput output(dir / "out.txt");
    std::ofstream(output.temporary()) << "new";
    CHECK_THROWS_WITH(output.fail("write failed"), (dir / "out.txt").string() + ": write failed");
  }
  {
    TemporaryOutput output(dir / "out.txt");
    std::ofstream(output.temporary()) << "new";
    output.commit();
  }
  CHECK(slurp(dir / "out.txt") == "new");
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir.path())) files += entry.is_regular_file();
  CHECK(files == 1);
}
