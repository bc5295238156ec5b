// The one CSV tokenizer and writer (src/core/csv.cpp) behind the tracking and results CSVs.

#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

#include "facetrack/core/csv.hpp"
#include "facetrack/core/error.hpp"
#include "test_data.hpp"

using namespace facetrack;
using facetrack::testing::slurp;
using facetrack::testing::TempDir;

namespace {

std::vector<std::vector<std::string>> read_all(const std::string& text) {
  CsvReader reader = CsvReader::from_text(text, "t.csv");
  std::vector<std::vector<std::string>> rows;
  for (std::vector<std::string> fields; reader.next(fields);) rows.push_back(fields);
  return rows;
}

using Rows = std::vector<std::vector<std::string>>;

}  // namespace

TEST_CASE("csv: fields, quotes, blanks around unquoted fields, blank lines") {
  CHECK(read_all("a,b,c\n") == Rows{{"a", "b", "c"}});
  CHECK(read_all(" a ,\tb\t, c") == Rows{{"a", "b", "c"}});
  CHECK(read_all("a,,c\n,\n") == Rows{{"a", "", "c"}, {"", ""}});
  CHECK(read_all("\"a,b\",\"say \"\"cheese\"\"\",\" padded \"") == Rows{{"a,b", "say \"cheese\"", " padded "}});
  CHECK(read_all("  \"q\"  ,x") == Rows{{"q", "x"}});
  CHECK(read_all("\n  \n1\n\n2\n") == Rows{{"1"}, {"2"}});
  CHECK(read_all("").empty());
}

TEST_CASE("csv: any line end, and a UTF-8 byte order mark, read the same") {
  const Rows expected{{"a", "b"}, {"1", "2"}};
  CHECK(read_all("a,b\n1,2\n") == expected);
  CHECK(read_all("a,b\r\n1,2\r\n") == expected);
  CHECK(read_all("a,b\r1,2\r") == expected);
  CHECK(read_all("a,b\r1,2") == expected);
  CHECK(read_all("\xef\xbb\xbf"
                 "a,b\n1,2\n") == expected);
}

TEST_CASE("csv: a broken quote names the file and the line") {
  CHECK_THROWS_WITH(read_all("a\n\"open,b\n"), Catch::Contains("t.csv:2: unterminated quoted field"));
  CHECK_THROWS_WITH(read_all("\"a\"b,c\n"), Catch::Contains("t.csv:1: text after the closing quote of field 1"));
}

TEST_CASE("csv: csv_field quotes what needs it, and the reader takes it back exactly") {
  CHECK(csv_field("plain.jpg") == "plain.jpg");
  CHECK(csv_field("") == "");
  CHECK(csv_field("a,b.jpg") == "\"a,b.jpg\"");
  CHECK(csv_field("say \"cheese\".jpg") == "\"say \"\"cheese\"\".jpg\"");
  CHECK(csv_field(" lead") == "\" lead\"");
  CHECK(csv_field("trail\t") == "\"trail\t\"");
  CHECK_THROWS_AS(csv_field("two\nlines"), Error);
  CHECK_THROWS_AS(csv_field("cr\r"), Error);
  const std::vector<std::string> awkward{"a,b", "\"", " x ", "é,ü", "", "\"\"", ",", "plain"};
  std::string line;
  for (const auto& text : awkward) line += (line.empty() ? "" : ",") + csv_field(text);
  CHECK(read_all(line) == Rows{awkward});
}

TEST_CASE("csv: numbers are written and read in one form") {
  std::string out;
  append_fixed(out, 1234.5, 3);
  out += ";";
  append_fixed(out, -0.0004, 3);
  out += ";";
  append_general(out, 0.75, 6);
  out += ";";
  append_general(out, 1.5e-7, 6);
  out += ";";
  append_fixed(out, std::numeric_limits<double>::max(), 1);  // 309 digits: no truncation
  CHECK(out.rfind("1234.500;-0.000;0.75;1.5e-07;17976931348623157", 0) == 0);
  CHECK(out.size() == std::string("1234.500;-0.000;0.75;1.5e-07;").size() + 309 + 2);

  double value = 0;
  CHECK(parse_number("1234.5", value));
  CHECK(value == 1234.5);
  CHECK(parse_number("+2", value));
  CHECK(value == 2);
  CHECK(parse_number("-1e3", value));
  CHECK(value == -1000);
  CHECK(parse_number(".5", value));
  CHECK(value == 0.5);
  for (const char* bad : {"", "+", "+-1", "1,5", "0x10", "inf", "-inf", "nan", "1e999", "1.5.2", " 1", "abc", "1 "})
    CHECK_FALSE(parse_number(bad, value));
}

TEST_CASE("csv: the writer renames onto the output on close, and leaves nothing when dropped") {
  TempDir dir;
  {
    CsvWriter writer(dir / "w.csv");
    writer.write_line("a,b");
    writer.write_line("1,2");
    CHECK_FALSE(std::filesystem::exists(dir / "w.csv"));
    writer.close();
  }
  CHECK(slurp(dir / "w.csv") == "a,b\n1,2\n");
  {
    CsvWriter writer(dir / "w.csv");
    writer.write_line("replaced");
  }  // not closed: the old file stays, no temporary file is left
  CHECK(slurp(dir / "w.csv") == "a,b\n1,2\n");
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir.path())) files += entry.is_regular_file();
  CHECK(files == 1);
  CHECK_THROWS_WITH(CsvWriter(dir / "no/such/folder/w.csv"), Catch::Contains("folder does not exist"));
}
