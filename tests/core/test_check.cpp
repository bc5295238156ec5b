#include <catch2/catch.hpp>
#include <stdexcept>
#include <string>

#include "facetrack/core/check.hpp"
#include "facetrack/core/geometry.hpp"

namespace {

int checked_half(int even) {
  FACETRACK_CHECK(even % 2 == 0);
  return even / 2;
}

}  // namespace

TEST_CASE("FACETRACK_CHECK passes a true condition and throws logic_error naming a false one, in every build",
          "[check]") {
  CHECK(checked_half(8) == 4);
  try {
    checked_half(7);
    FAIL("a false check did not throw");
  } catch (const std::logic_error& e) {
    const std::string message = e.what();
    CHECK(message.find("internal check failed: even % 2 == 0") != std::string::npos);
    CHECK(message.find("test_check.cpp:") != std::string::npos);
  }
}

TEST_CASE("A library call with a programmer error throws logic_error, not facetrack::Error", "[check]") {
  // as_shape needs an even number of coordinates: passing 3 is a bug of the caller.
  CHECK_THROWS_AS(facetrack::as_shape(Eigen::VectorXd::Zero(3)), std::logic_error);
}
