facetrack_add_test(NAME test_track
  SOURCES test_face_detector.cpp test_face_model_training.cpp test_head_pose.cpp test_profile_views.cpp
          test_start_regressor.cpp test_tracker.cpp test_image_aligner.cpp
  LABELS track)
