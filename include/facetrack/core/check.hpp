#pragma once
// Always-on checks for programmer errors: wrong sizes passed between library calls, broken
// invariants. Unlike the C assert macro they stay in Release builds (the build the tests and users run),
// and they throw std::logic_error rather than abort, so a host program can report the bug.
// Bad input (files, images, options) is never a check failure: it is a facetrack::Error.

#include <stdexcept>

namespace facetrack::detail {

[[noreturn]] void throw_check_failure(const char* condition, const char* file, int line);

}  // namespace facetrack::detail

// Throws std::logic_error("facetrack: internal check failed: <condition> (<file>:<line>)").
#define FACETRACK_CHECK(condition)                                                              \
  do {                                                                                          \
    if (!(condition)) ::facetrack::detail::throw_check_failure(#condition, __FILE__, __LINE__); \
  } while (false)
