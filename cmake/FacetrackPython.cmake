# What the Python bindings (python/, FACETRACK_BUILD_PYTHON) build with: a Python 3 interpreter
# with its headers, and pybind11 (Debian's pybind11-dev). Why pybind11: docs/dependencies.md.
#
# The interpreter is the one the bindings are built for and the tests run: Python3_EXECUTABLE
# when given, else the first python3 that imports numpy, of the one first on PATH and Debian's
# /usr/bin/python3 (python3-numpy and python3-opencv serve Debian's interpreter, which need not
# be the python3 first on PATH, e.g. under pyenv).
if(NOT Python3_EXECUTABLE)
  find_program(_facetrack_path_python3 NAMES python3)
  set(_facetrack_python_candidates ${_facetrack_path_python3} /usr/bin/python3)
  unset(_facetrack_path_python3 CACHE)
  foreach(candidate IN LISTS _facetrack_python_candidates)
    if(EXISTS "${candidate}")
      execute_process(COMMAND "${candidate}" -c "import numpy" RESULT_VARIABLE numpy_missing OUTPUT_QUIET ERROR_QUIET)
      if(numpy_missing EQUAL 0)
        set(Python3_EXECUTABLE "${candidate}" CACHE FILEPATH "The Python interpreter of the bindings and their tests")
        break()
      endif()
    endif()
  endforeach()
endif()
find_package(Python3 3.7 REQUIRED COMPONENTS Interpreter Development.Module)
execute_process(COMMAND "${Python3_EXECUTABLE}" -c "import numpy" RESULT_VARIABLE numpy_missing OUTPUT_QUIET ERROR_QUIET)
if(NOT numpy_missing EQUAL 0)
  message(WARNING "${Python3_EXECUTABLE} cannot import numpy, which the facetrack module needs at run time and its "
                  "tests too: run scripts/install-deps.sh (python3-numpy), or give -DPython3_EXECUTABLE=...")
endif()

find_package(pybind11 2.6 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(FATAL_ERROR "pybind11 was not found, which the Python bindings need: run scripts/install-deps.sh "
                      "(pybind11-dev), or configure with -DFACETRACK_BUILD_PYTHON=OFF")
endif()

# Where `cmake --install` puts the package, relative to the prefix (or absolute): the prefix's
# site-packages, as a virtual environment or a non-Debian Python has it. Debian's own python3
# reads <prefix>/lib/python3.X/dist-packages instead under /usr/local.
set(FACETRACK_PYTHON_INSTALL_DIR "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/site-packages"
    CACHE STRING "Where the facetrack Python package is installed (relative to the install prefix, or absolute)")
# Say so when the interpreter would not find the package installed to CMAKE_INSTALL_PREFIX (as
# Debian's python3 for /usr/local, which reads dist-packages there): PYTHONPATH, or another
# FACETRACK_PYTHON_INSTALL_DIR, is then needed.
if(IS_ABSOLUTE "${FACETRACK_PYTHON_INSTALL_DIR}")
  set(_facetrack_python_target "${FACETRACK_PYTHON_INSTALL_DIR}")
else()
  set(_facetrack_python_target "${CMAKE_INSTALL_PREFIX}/${FACETRACK_PYTHON_INSTALL_DIR}")
endif()
execute_process(COMMAND "${Python3_EXECUTABLE}" -c "import sys; print(sys.argv[1] in sys.path)" "${_facetrack_python_target}"
                OUTPUT_VARIABLE _facetrack_python_reads OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT _facetrack_python_reads STREQUAL "True")
  message(STATUS "facetrack: cmake --install puts the Python package in ${_facetrack_python_target}, which "
                 "${Python3_EXECUTABLE} does not read by itself: set PYTHONPATH to it, or configure with "
                 "-DFACETRACK_PYTHON_INSTALL_DIR=... (e.g. lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages for Debian's python3 under /usr/local)")
endif()
