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
  # Eigen takes glibc's malloc as 16-byte aligned, except when it sees __SANITIZE_ADDRESS__: then
  # it allocates with its own header (handmade_aligned_malloc). Memory would then cross between
  # the two ways (Ceres' GradientChecker results freed in our tests, our matrices freed in the
  # uninstrumented examples/consumer), and free the wrong pointer. AddressSanitizer's malloc is
  # 16-byte aligned on x86-64 as glibc's is, so keep one allocation path for all the code.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()
if(FACETRACK_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "FACETRACK_BUILD_FUZZERS needs clang's libFuzzer: configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
