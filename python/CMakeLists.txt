# The Python bindings: the pybind11 module facetrack._facetrack over the static libraries, and
# the package around it, in build/python/facetrack (so PYTHONPATH=build/python finds it) and,
# by `cmake --install`, in the prefix's site-packages (FACETRACK_PYTHON_INSTALL_DIR).

# NO_EXTRAS: no link-time optimisation and no stripping (a slow link on a small machine for
# nothing the bindings need: the work is in the libraries).
pybind11_add_module(facetrack_python MODULE NO_EXTRAS
  bindings/module.cpp bindings/image_input.cpp bindings/fit_bindings.cpp bindings/track_bindings.cpp
  bindings/retarget_bindings.cpp)
set(package_dir ${PROJECT_BINARY_DIR}/python/facetrack)
set_target_properties(facetrack_python PROPERTIES OUTPUT_NAME _facetrack LIBRARY_OUTPUT_DIRECTORY ${package_dir})
target_link_libraries(facetrack_python PRIVATE facetrack::facetrack)
target_compile_options(facetrack_python PRIVATE -Wall -Wextra)

# The installed module finds the shipped models of its own prefix (share/facetrack/models) by
# this path from its folder.
if(IS_ABSOLUTE "${FACETRACK_PYTHON_INSTALL_DIR}")
  set(python_package_install "${FACETRACK_PYTHON_INSTALL_DIR}/facetrack")
  set(models_install "${CMAKE_INSTALL_FULL_DATADIR}/facetrack/models")
else()
  # Both under the prefix, whichever it is at install time (cmake --install --prefix).
  set(python_package_install "/${FACETRACK_PYTHON_INSTALL_DIR}/facetrack")
  set(models_install "/${CMAKE_INSTALL_DATADIR}/facetrack/models")
endif()
file(RELATIVE_PATH python_to_models "${python_package_install}" "${models_install}")
# The package in the build tree does not look there (it finds the source tree's models).
target_compile_definitions(facetrack_python PRIVATE FACETRACK_VERSION="${PROJECT_VERSION}"
                                                    FACETRACK_PYTHON_TO_MODELS="${python_to_models}"
                                                    FACETRACK_PYTHON_BUILD_PACKAGE="${package_dir}")

set(package_files __init__.py __init__.pyi py.typed)
foreach(file IN LISTS package_files)
  configure_file(facetrack/${file} ${package_dir}/${file} COPYONLY)
  list(APPEND installed_files ${package_dir}/${file})
endforeach()

install(TARGETS facetrack_python LIBRARY DESTINATION ${FACETRACK_PYTHON_INSTALL_DIR}/facetrack)
install(FILES ${installed_files} DESTINATION ${FACETRACK_PYTHON_INSTALL_DIR}/facetrack)
