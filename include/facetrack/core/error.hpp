#pragma once
// The one exception type of the library: bad input (files, images, options), never bugs.
// Programmer errors are FACETRACK_CHECKs (check.hpp); losing a face while tracking is a status, not an error.

#include <stdexcept>
#include <string>

namespace facetrack {

class Error : public std::runtime_error {
 public:
  // The message is kept one printable line: NUL bytes, line breaks, other control characters
  // and bytes that are not UTF-8 (from a file's content quoted in it) are escaped as \xNN
  // (printable() in file_error.hpp), so what() shows all of it.
  explicit Error(const std::string& message);
};

}  // namespace facetrack
