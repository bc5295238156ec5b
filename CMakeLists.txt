cmake_minimum_required(VERSION 3.16)
project(facetrack VERSION 0.1.0 LANGUAGES CXX)

# facetrack: face tracking with a CLM + AAM-texture fitter, and blendshape animation.
# The layout mirrors the architecture: one static library per module under src/, public
# headers under include/facetrack/, thin CLIs under apps/, the Python bindings under python/,
# tests under tests/<library>/.

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(FACETRACK_BUILD_TESTS "Build the Catch2 test suite" ON)
option(FACETRACK_BUILD_APPS "Build the ft-* command-line tools" ON)
option(FACETRACK_BUILD_BENCHMARKS "Build the benchmarks" ON)
option(FACETRACK_BUILD_PYTHON "Build the Python bindings (import facetrack; needs pybind11, see python/)" ON)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)

include(GNUInstallDirs)
include(cmake/FacetrackSanitizers.cmake)
include(cmake/FacetrackDependencies.cmake)
include(cmake/FacetrackHelpers.cmake)
if(FACETRACK_BUILD_PYTHON)
  include(cmake/FacetrackPython.cmake)
endif()

add_subdirectory(src)
# What the tools and the benchmarks share (option binding, plots): ft_tool_support.
if(FACETRACK_BUILD_APPS OR FACETRACK_BUILD_BENCHMARKS)
  add_subdirectory(apps/support)
endif()
if(FACETRACK_BUILD_APPS)
  add_subdirectory(apps)
endif()
if(FACETRACK_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(FACETRACK_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(FACETRACK_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
if(FACETRACK_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()

include(cmake/FacetrackPackaging.cmake)
