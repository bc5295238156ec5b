# The shared Catch2 main and the helpers that find ../shared (FACETRACK_DATA).
add_library(facetrack_test_support STATIC support/test_main.cpp support/test_data.cpp)
target_include_directories(facetrack_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(facetrack_test_support PUBLIC Catch2::Catch2 facetrack::facetrack opencv_imgproc opencv_imgcodecs)
target_compile_definitions(facetrack_test_support PUBLIC FACETRACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_subdirectory(core)
add_subdirectory(models)
add_subdirectory(patches)
add_subdirectory(fit)
add_subdirectory(track)
if(FACETRACK_BUILD_APPS)
  add_subdirectory(apps)
endif()
# In the sanitizer build the Python module is instrumented but the interpreter is not:
# AddressSanitizer's runtime has to be loaded first, so python runs with it preloaded, and with
# the C++ runtime right after it (else ASan's __cxa_throw interceptor finds no __cxa_throw to
# call, python not being linked with libstdc++, and the first C++ exception aborts). Leak
# checking is off there: the interpreter does not free its own heap at exit, and the library code
# the Python tests reach is leak-checked by the C++ tests.
set(python_sanitizer_environment "")
set(sanitizer_preload "")
if(FACETRACK_SANITIZE)
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so
                  OUTPUT_VARIABLE asan_runtime OUTPUT_STRIP_TRAILING_WHITESPACE)
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libstdc++.so
                  OUTPUT_VARIABLE cxx_runtime OUTPUT_STRIP_TRAILING_WHITESPACE)
  set(sanitizer_preload "${asan_runtime}:${cxx_runtime}")
  set(python_sanitizer_environment LD_PRELOAD=${sanitizer_preload} ASAN_OPTIONS=detect_leaks=0)
endif()
if(FACETRACK_BUILD_PYTHON)
  add_subdirectory(python)
endif()

# The installed package works for a program outside this tree (examples/consumer).
# With the Python bindings, the installed package too (import facetrack from site-packages).
set(install_python_check "")
if(FACETRACK_BUILD_PYTHON AND NOT IS_ABSOLUTE "${FACETRACK_PYTHON_INSTALL_DIR}")
  set(install_python_check -DPYTHON=${Python3_EXECUTABLE} -DPYTHON_INSTALL_DIR=${FACETRACK_PYTHON_INSTALL_DIR}
      -DPYTHON_PRELOAD=${sanitizer_preload})
endif()
add_test(NAME install_consumer
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -DWORK_DIR=${PROJECT_BINARY_DIR}/install-test ${install_python_check}
          -P ${PROJECT_SOURCE_DIR}/cmake/TestInstall.cmake)
set_tests_properties(install_consumer PROPERTIES LABELS install)
add_subdirectory(retarget)
add_subdirectory(live)

# The dependency rule between the modules (docs/architecture.md), from the #include lines; and
# that the check itself catches a tree that breaks it.
add_test(NAME layering
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -P ${PROJECT_SOURCE_DIR}/cmake/CheckLayering.cmake)
add_test(NAME layering_catches_violations
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DWORK_DIR=${PROJECT_BINARY_DIR}/layering-test
          -P ${PROJECT_SOURCE_DIR}/cmake/TestLayeringCatches.cmake)
set_tests_properties(layering layering_catches_violations PROPERTIES LABELS layering)
