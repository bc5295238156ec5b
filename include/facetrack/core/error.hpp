#pragma once
// The one exception type of the library: bad input (files, images, options), never bugs.
// Programmer errors are FACETRACK_CHECKs (check.hpp); losing a face while tracking is a status, not an error.

#include <stdexcept>
#include <string>

namespace facetrack {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace facetrack
