#include "facetrack/core/check.hpp"

#include <string>

namespace facetrack::detail {

void throw_check_failure(const char* condition, const char* file, int line) {
  throw std::logic_error(std::string("facetrack: internal check failed: ") + condition + " (" + file + ":" +
                         std::to_string(line) + ")");
}

}  // namespace facetrack::detail
