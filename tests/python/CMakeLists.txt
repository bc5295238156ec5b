# The Python bindings' tests (unittest, so no other package): one ctest per file, run by the
# interpreter the module was built for, with PYTHONPATH=build/python. The comparisons with
# ft-track run the built tool and skip themselves without it (FACETRACK_BUILD_APPS=OFF) or
# without ../shared.
set(python_tests test_api test_stub test_images test_video test_examples test_benchmarks)
set(python_environment PYTHONPATH=${PROJECT_BINARY_DIR}/python PYTHONDONTWRITEBYTECODE=1
    FACETRACK_SOURCE_DIR=${PROJECT_SOURCE_DIR} FACETRACK_BIN_DIR=${PROJECT_BINARY_DIR}/bin
    ${python_sanitizer_environment})  # tests/CMakeLists.txt: the sanitizer build's preload
foreach(name IN LISTS python_tests)
  add_test(NAME python_${name} COMMAND ${Python3_EXECUTABLE} -m unittest -v ${name}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(python_${name} PROPERTIES
    LABELS python
    ENVIRONMENT "${python_environment}")
endforeach()
