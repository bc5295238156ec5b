# ctest script: installs the build into a temporary prefix, then configures, builds and runs
# examples/consumer against it with find_package(facetrack); the installed ft-track and (with
# -DPYTHON) the installed Python package find the installed model.
# Called with -DBUILD_DIR=... -DSOURCE_DIR=... -DWORK_DIR=... [-DPYTHON=... -DPYTHON_INSTALL_DIR=...
# -DPYTHON_PRELOAD=<the sanitizer build's runtimes to preload, AddressSanitizer's first: tests/CMakeLists.txt>]
file(REMOVE_RECURSE ${WORK_DIR})
execute_process(COMMAND ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${WORK_DIR}/prefix
                RESULT_VARIABLE rc OUTPUT_QUIET)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "install failed")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -S ${SOURCE_DIR}/examples/consumer -B ${WORK_DIR}/build
                        -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix -DCMAKE_BUILD_TYPE=Release
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "configuring the consumer against the installed package failed")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${WORK_DIR}/build RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "building the consumer failed")
endif()
execute_process(COMMAND ${WORK_DIR}/build/consumer RESULT_VARIABLE rc OUTPUT_VARIABLE out)
message(STATUS "${out}")
if(NOT rc EQUAL 0 OR NOT out MATCHES "consumer ok")
  message(FATAL_ERROR "the consumer did not run correctly")
endif()
# The installed ft-track finds the shipped model in its own prefix (not in the source tree).
if(EXISTS ${SOURCE_DIR}/models/face68.ftm)
  # A tiny blank image (ASCII PGM): no face, so a quick run that names the model it loaded.
  file(MAKE_DIRECTORY ${WORK_DIR}/images)
  string(REPEAT "128 " 1024 pixels)
  file(WRITE ${WORK_DIR}/images/blank.pgm "P2\n32 32\n255\n${pixels}\n")
  execute_process(COMMAND ${CMAKE_COMMAND} -E env --unset=FACETRACK_MODEL
                          ${WORK_DIR}/prefix/bin/ft-track --images ${WORK_DIR}/images --csv ${WORK_DIR}/t.csv
                  RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_QUIET)
  if(NOT err MATCHES "model ${WORK_DIR}/prefix/share/facetrack/models/face68.ftm")
    message(FATAL_ERROR "the installed ft-track did not use the installed model: ${err}")
  endif()
  if(NOT rc EQUAL 0 OR NOT EXISTS ${WORK_DIR}/t.csv)
    message(FATAL_ERROR "the installed ft-track did not write the CSV: ${err}")
  endif()
endif()
# The installed Python package (with -DPYTHON=<interpreter> -DPYTHON_INSTALL_DIR=<relative to
# the prefix>, given when FACETRACK_BUILD_PYTHON is on) imports from the prefix's site-packages
# and finds the prefix's shipped model, from a folder outside the source tree.
if(PYTHON AND EXISTS ${SOURCE_DIR}/models/face68.ftm)
  set(site_packages ${WORK_DIR}/prefix/${PYTHON_INSTALL_DIR})
  set(python_preload "")
  if(PYTHON_PRELOAD)
    set(python_preload LD_PRELOAD=${PYTHON_PRELOAD} ASAN_OPTIONS=detect_leaks=0)
  endif()
  string(CONCAT check "import facetrack, numpy, pathlib\n"
            "assert pathlib.Path(facetrack.__file__).parent == pathlib.Path('${site_packages}/facetrack'), facetrack.__file__\n"
            "print('model', facetrack.FaceModel.default_path())\n"
            "aligner = facetrack.ImageAligner(facetrack.FaceModel.load())\n"
            "assert not aligner.align(numpy.full((32, 32), 128, numpy.uint8)).found\n"
            "print('python ok')\n")
  file(WRITE ${WORK_DIR}/check_python.py "${check}")
  execute_process(COMMAND ${CMAKE_COMMAND} -E env --unset=FACETRACK_MODEL --unset=FACETRACK_PRIOR
                          PYTHONPATH=${site_packages} ${python_preload} ${PYTHON} ${WORK_DIR}/check_python.py
                  WORKING_DIRECTORY ${WORK_DIR} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  message(STATUS "${out}")
  if(NOT rc EQUAL 0 OR NOT out MATCHES "python ok")
    message(FATAL_ERROR "the installed Python package did not work: ${err}")
  endif()
  if(NOT out MATCHES "model ${WORK_DIR}/prefix/share/facetrack/models/face68.ftm")
    message(FATAL_ERROR "the installed Python package did not use the installed model: ${out}")
  endif()
endif()
file(REMOVE_RECURSE ${WORK_DIR})
