#include "facetrack/core/csv.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>

#include "facetrack/core/check.hpp"
#include "facetrack/core/error.hpp"
#include "facetrack/core/file_error.hpp"

namespace fs = std::filesystem;

namespace facetrack {

namespace {

bool is_blank(char c) {
  return c == ' ' || c == '\t';
}

std::string_view trim(std::string_view text) {
  while (!text.empty() && is_blank(text.front())) text.remove_prefix(1);
  while (!text.empty() && is_blank(text.back())) text.remove_suffix(1);
  return text;
}

// Reads the quoted field whose opening quote is line[i] into `field`, and moves i past its
// closing quote.
void read_quoted(const std::string& line, std::size_t& i, std::string& field, const TextLines& at) {
  for (++i;; ++i) {
    if (i >= line.size()) at.fail("unterminated quoted field");
    if (line[i] != '"') {
      field += line[i];
    } else if (i + 1 < line.size() && line[i + 1] == '"') {
      field += '"';  // a doubled quote stands for one
      ++i;
    } else {
      ++i;
      return;
    }
  }
}

// Splits one line into its fields by the rule of csv.hpp.
void split_fields(const std::string& line, std::vector<std::string>& fields, const TextLines& at) {
  fields.clear();
  std::size_t i = 0;
  for (;;) {
    while (i < line.size() && is_blank(line[i])) ++i;
    if (i < line.size() && line[i] == '"') {
      std::string field;
      read_quoted(line, i, field, at);
      while (i < line.size() && is_blank(line[i])) ++i;
      if (i < line.size() && line[i] != ',')
        at.fail("text after the closing quote of field " + std::to_string(fields.size() + 1));
      fields.push_back(std::move(field));
    } else {
      const std::size_t end = std::min(line.find(',', i), line.size());
      fields.emplace_back(trim(std::string_view(line).substr(i, end - i)));
      i = end;
    }
    if (i >= line.size()) return;
    ++i;  // the comma
  }
}

void append_number(std::string& out, double value, std::chars_format format, int precision) {
  // Wide enough for any double in fixed notation (DBL_MAX has 309 digits before the point).
  char buffer[400];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value, format, precision);
  FACETRACK_CHECK(result.ec == std::errc());
  out.append(buffer, result.ptr);
}

}  // namespace

std::string csv_field(std::string_view text) {
  if (text.find_first_of("\r\n") != std::string_view::npos)
    throw Error("CSV: the field " + in_quotes(text) + " contains a line break");
  const bool needs_quotes = text.find_first_of(",\"") != std::string_view::npos ||
                            (!text.empty() && (is_blank(text.front()) || is_blank(text.back())));
  if (!needs_quotes) return std::string(text);
  std::string field = "\"";
  for (char c : text) field += c == '"' ? std::string("\"\"") : std::string(1, c);
  return field + "\"";
}

void append_fixed(std::string& out, double value, int decimals) {
  append_number(out, value, std::chars_format::fixed, decimals);
}

void append_general(std::string& out, double value, int significant) {
  append_number(out, value, std::chars_format::general, significant);
}

bool parse_number(std::string_view text, double& value) {
  // from_chars takes a '-' but not a '+'; "+-1" stays refused.
  if (text.size() > 1 && text[0] == '+' && text[1] != '-') text.remove_prefix(1);
  if (text.empty()) return false;
  const char* end = text.data() + text.size();
  const auto [stop, error] = std::from_chars(text.data(), end, value);
  return error == std::errc() && stop == end && std::isfinite(value);
}

// ---------------------------------------------------------------------------------------------
// Reader

CsvReader::CsvReader(const fs::path& path, const std::string& what) : lines_(path, what) {}

CsvReader CsvReader::from_text(std::string text, fs::path source) {
  return CsvReader(TextLines::from_text(std::move(text), std::move(source)));
}

bool CsvReader::next(std::vector<std::string>& fields) {
  while (lines_.next(line_)) {
    if (trim(line_).empty()) continue;
    split_fields(line_, fields, lines_);
    return true;
  }
  return false;
}

// ---------------------------------------------------------------------------------------------
// Writer

CsvWriter::CsvWriter(fs::path path) : output_(std::move(path)) {
  file_ = std::fopen(output_.temporary().c_str(), "wb");
  if (!file_) output_.fail("cannot write (permission denied or read-only folder)");
}

CsvWriter::~CsvWriter() {
  if (file_) std::fclose(file_);  // the TemporaryOutput then removes the unfinished file
}

void CsvWriter::write_line(std::string_view line) {
  if (!file_) throw Error(path().string() + ": write after close");
  std::fwrite(line.data(), 1, line.size(), file_);
  std::fputc('\n', file_);
}

void CsvWriter::close() {
  if (!file_) return;
  const bool written = std::fflush(file_) == 0 && !std::ferror(file_);
  const bool closed = std::fclose(file_) == 0;
  file_ = nullptr;
  if (!written || !closed) output_.fail("write failed (disk full?)");
  output_.commit();
}

}  // namespace facetrack
