facetrack_add_test(NAME test_retarget
  SOURCES test_avatar.cpp test_avatar_files.cpp test_key_shapes.cpp test_cost_functions.cpp test_retargeter.cpp
          test_animation_prior.cpp test_gltf_render.cpp test_sequence_retargeter.cpp test_sequence_timeline.cpp
          test_calibration.cpp test_box_qp.cpp test_landmark_smoothing.cpp
  LIBS Ceres::ceres opencv_imgproc
  LABELS retarget)
# The cost functions are private (src/retarget/cost_functions.hpp).
target_include_directories(test_retarget PRIVATE ${PROJECT_SOURCE_DIR}/src)

# ft-retarget end to end (runs the built executable).
facetrack_add_test(NAME test_ft_retarget SOURCES test_ft_retarget.cpp LIBS opencv_videoio LABELS retarget apps)
add_dependencies(test_ft_retarget ft-retarget)
target_compile_definitions(test_ft_retarget PRIVATE FACETRACK_BIN_DIR="${PROJECT_BINARY_DIR}/bin")

# --gltf on a textured, skinned character (ft-track and ft-retarget), checked by the Khronos glTF
# validator, which the fixture installs with npm (skipped with a WARN without node/npm).
add_test(NAME gltf_validator_setup
  COMMAND ${CMAKE_COMMAND} -DDIR=${PROJECT_BINARY_DIR}/tools/gltf-validator
          -P ${PROJECT_SOURCE_DIR}/cmake/InstallGltfValidator.cmake)
set_tests_properties(gltf_validator_setup PROPERTIES FIXTURES_SETUP gltf_validator LABELS retarget)
facetrack_add_test(NAME test_gltf_export SOURCES test_gltf_export.cpp LIBS TinyGLTF::TinyGLTF opencv_imgcodecs
  LABELS retarget apps)
add_dependencies(test_gltf_export ft-retarget ft-track)
target_compile_definitions(test_gltf_export PRIVATE FACETRACK_BIN_DIR="${PROJECT_BINARY_DIR}/bin"
  FACETRACK_GLTF_VALIDATOR_DIR="${PROJECT_BINARY_DIR}/tools/gltf-validator"
  FACETRACK_VALIDATE_SCRIPT="${PROJECT_SOURCE_DIR}/tests/tools/validate_gltf.js")
set_tests_properties(test_gltf_export PROPERTIES FIXTURES_REQUIRED gltf_validator)
