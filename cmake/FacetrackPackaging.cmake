# Install rules and the CMake package: find_package(facetrack) gives facetrack::facetrack.
include(CMakePackageConfigHelpers)

get_property(facetrack_libraries GLOBAL PROPERTY FACETRACK_LIBRARIES)

install(TARGETS facetrack ${facetrack_libraries}
  EXPORT facetrackTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY include/facetrack DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT facetrackTargets NAMESPACE facetrack::
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/facetrack)

configure_package_config_file(cmake/facetrackConfig.cmake.in
  ${PROJECT_BINARY_DIR}/facetrackConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/facetrack)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/facetrackConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/facetrackConfig.cmake
              ${PROJECT_BINARY_DIR}/facetrackConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/facetrack)

# Shipped models (trained by ft-train, see docs/results.md) go to share/facetrack/models.
if(EXISTS ${PROJECT_SOURCE_DIR}/models)
  install(DIRECTORY models/ DESTINATION ${CMAKE_INSTALL_DATADIR}/facetrack/models
          FILES_MATCHING PATTERN "*.ftm")
endif()
