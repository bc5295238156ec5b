# One static library per module; each may use only the ones above it (docs/architecture.md).
add_subdirectory(core)
add_subdirectory(models)
add_subdirectory(patches)
add_subdirectory(fit)
add_subdirectory(track)
add_subdirectory(retarget)
add_subdirectory(live)

# The umbrella target users link: facetrack::facetrack.
get_property(facetrack_libraries GLOBAL PROPERTY FACETRACK_LIBRARIES)
add_library(facetrack INTERFACE)
add_library(facetrack::facetrack ALIAS facetrack)
target_link_libraries(facetrack INTERFACE ${facetrack_libraries})
# An instrumented build's libraries need the sanitizer runtimes in every program that links them,
# also outside this tree (the installed package's consumers).
if(FACETRACK_SANITIZE)
  target_link_options(facetrack INTERFACE ${FACETRACK_SANITIZER_LINK_FLAGS})
endif()
