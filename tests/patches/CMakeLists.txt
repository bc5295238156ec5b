facetrack_add_test(NAME test_patches SOURCES test_patch_experts.cpp LABELS patches)
target_include_directories(test_patches PRIVATE ${PROJECT_SOURCE_DIR}/src/patches)
target_link_libraries(test_patches PRIVATE opencv_imgproc)
