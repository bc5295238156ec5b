facetrack_add_test(NAME test_track SOURCES test_face_detector.cpp test_face_model_training.cpp test_head_pose.cpp test_profile_views.cpp test_start_regressor.cpp LABELS track)
target_include_directories(test_track PRIVATE ${PROJECT_SOURCE_DIR}/tests/models)
