# Instrumented builds, each in its own build folder (docs/architecture.md, "Build options"):
# - FACETRACK_SANITIZE: everything with AddressSanitizer and UndefinedBehaviorSanitizer, for the
#   whole test suite (scripts/test.sh --sanitize, build-sanitize/);
# - FACETRACK_BUILD_FUZZERS: the libFuzzer harnesses of fuzz/ with the libraries instrumented for
#   coverage and the same sanitizers (clang only; scripts/fuzz.sh, build-fuzz/).
# Undefined behaviour stops the program (-fno-sanitize-recover), so a test or a harness fails on
# it instead of printing a line that nobody reads.
option(FACETRACK_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(FACETRACK_BUILD_FUZZERS "Build the libFuzzer harnesses of fuzz/ (needs clang)" OFF)

set(FACETRACK_SANITIZER_LINK_FLAGS -fsanitize=address,undefined)
if(FACETRACK_SANITIZE OR FACETRACK_BUILD_FUZZERS)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(${FACETRACK_SANITIZER_LINK_FLAGS})
endif()
if(FACETRACK_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "FACETRACK_BUILD_FUZZERS needs clang's libFuzzer: configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
