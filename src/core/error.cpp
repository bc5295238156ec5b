#include "facetrack/core/error.hpp"

#include "facetrack/core/file_error.hpp"

namespace facetrack {

Error::Error(const std::string& message) : std::runtime_error(printable(message, std::string::npos)) {}

}  // namespace facetrack
