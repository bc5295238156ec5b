#pragma once
// CSV files: the one tokenizer and writer behind every CSV of the library (the tracking CSV,
// tracking_csv.hpp; the results CSV, results_csv.hpp) and the tools' reports.
//
// One rule for all of them (RFC 4180, without line breaks inside a field):
// - fields are separated by commas and rows by line ends (LF, CR LF or CR; TextLines);
// - a field is written in double quotes when it contains a comma or a quote or begins or ends
//   with a space or a tab; inside the quotes a quote is doubled ("say ""cheese"".jpg");
// - read back, the spaces and tabs around an unquoted field are dropped (a hand-edited
//   "1, 2" is "1" and "2"), and a quoted field is taken exactly; blank lines are skipped;
// - numbers are written and read in one form, 1234.5 (never 1234,5), whatever the locale of
//   the process (std::to_chars and std::from_chars, which ignore it): a host program that calls
//   setlocale(LC_ALL, "") in a comma-decimal locale writes files that read back.

#include <cstdio>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "facetrack/core/input_file.hpp"
#include "facetrack/core/output_file.hpp"

namespace facetrack {

// One CSV field: `text` as is, or quoted (inner quotes doubled) when the rule above asks for it.
// Throws Error for a line break, which no CSV line can hold.
std::string csv_field(std::string_view text);

// Numbers in the CSV form: `decimals` digits after the point (as printf's %.Nf) or
// `significant` digits (as %.Ng).
void append_fixed(std::string& out, double value, int decimals);
void append_general(std::string& out, double value, int significant);
// A finite decimal number (an optional sign, digits, a point, an exponent); false for anything
// else, including hexadecimal, "inf", "nan" and an empty field.
bool parse_number(std::string_view text, double& value);

// The rows of a CSV file, one vector of fields each, blank lines skipped.
class CsvReader {
 public:
  // Opens a regular file; throws Error naming it.
  CsvReader(const std::filesystem::path& path, const std::string& what);
  // Reads `text` as the content of a file named `source`.
  static CsvReader from_text(std::string text, std::filesystem::path source);

  // The next row's fields; false at the end. Throws Error ("<file>:<line>: ...") for an
  // unterminated quote or text after a closing quote.
  bool next(std::vector<std::string>& fields);
  std::size_t line_number() const { return lines_.line_number(); }
  const std::filesystem::path& source() const { return lines_.source(); }
  // Throws Error("<file>:<line>: <what>") for the row next() returned last.
  [[noreturn]] void fail(const std::string& what) const { lines_.fail(what); }

 private:
  explicit CsvReader(TextLines lines) : lines_(std::move(lines)) {}
  TextLines lines_;
  std::string line_;
};

// Writes a CSV file line by line to a TemporaryOutput, renamed onto the output by close(): a
// crash or an exception never leaves a truncated file or clobbers an existing one.
class CsvWriter {
 public:
  // Throws Error when the output cannot be written (output_file(), or no permission).
  explicit CsvWriter(std::filesystem::path path);
  ~CsvWriter();
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;

  // Appends `line` (fields already joined, e.g. with csv_field) and a line end.
  void write_line(std::string_view line);
  // Flushes and renames onto the output. Throws Error when writing failed (disk full).
  void close();
  const std::filesystem::path& path() const { return output_.path(); }

 private:
  TemporaryOutput output_;
  std::FILE* file_ = nullptr;
};

}  // namespace facetrack
