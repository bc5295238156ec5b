facetrack_add_test(NAME test_retarget
  SOURCES test_avatar.cpp test_avatar_files.cpp test_key_shapes.cpp test_cost_functions.cpp test_retargeter.cpp
          test_animation_prior.cpp test_gltf_render.cpp test_sequence_retargeter.cpp test_sequence_timeline.cpp
  LIBS Ceres::ceres opencv_imgproc
  LABELS retarget)
# The cost functions are private (src/retarget/cost_functions.hpp).
target_include_directories(test_retarget PRIVATE ${PROJECT_SOURCE_DIR}/src)

# ft-retarget end to end (runs the built executable).
facetrack_add_test(NAME test_ft_retarget SOURCES test_ft_retarget.cpp LIBS opencv_videoio LABELS retarget apps)
add_dependencies(test_ft_retarget ft-retarget)
target_compile_definitions(test_ft_retarget PRIVATE FACETRACK_BIN_DIR="${PROJECT_BINARY_DIR}/bin")
