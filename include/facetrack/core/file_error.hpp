#pragma once
// How an error message names a place in a file, and quotes what it found there.
//
// Messages are one line a user reads on a terminal: what a file contains (a section tag, a CSV
// field, a token, another library's message about it) may hold NUL bytes, control characters
// or bytes that are not UTF-8, and is quoted through printable(), which escapes them.

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>

namespace facetrack {

// `text` with every byte that is not printable escaped as \xNN: control characters (NUL, line
// breaks, tabs, ESC ...), DEL, and bytes that are not part of a valid UTF-8 sequence. Valid
// UTF-8 (a file name with accents) is kept as it is. At most `max_bytes` bytes of `text` are
// shown, then "...".
std::string printable(std::string_view text, std::size_t max_bytes = 200);

// printable(text, max_bytes) in single quotes: how a message quotes a token it could not read
// (not named quoted(), which argument-dependent lookup would confuse with std::quoted).
std::string in_quotes(std::string_view text, std::size_t max_bytes = 40);

// Throws Error("<path>:<line>: <what>"), or "<path>: <what>" for line 0: how the text readers
// name the place of a problem in a file.
[[noreturn]] void throw_file_error(const std::filesystem::path& path, std::size_t line, const std::string& what);

}  // namespace facetrack
