facetrack_add_test(NAME test_track
  SOURCES test_face_detector.cpp test_face_model_training.cpp test_head_pose.cpp test_profile_views.cpp
          test_start_regressor.cpp test_tracker.cpp test_image_aligner.cpp
          test_landmark_refiner.cpp
  LABELS track)
# The face detector's test compares the HOG fallback's box with dlib's own (src/track/hog_face_detector.hpp).
target_include_directories(test_track PRIVATE ${PROJECT_SOURCE_DIR}/src/track)
