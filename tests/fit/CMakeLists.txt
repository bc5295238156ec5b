facetrack_add_test(NAME test_fit SOURCES test_fitter.cpp test_response_map_regressor.cpp test_texture_term.cpp LABELS fit)
target_include_directories(test_fit PRIVATE ${PROJECT_SOURCE_DIR}/src/fit)
