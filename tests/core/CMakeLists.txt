facetrack_add_test(NAME test_core
  SOURCES test_geometry.cpp test_geometry3d.cpp test_landmarks.cpp test_label_offset.cpp test_dataset.cpp test_model_file.cpp test_image.cpp
          test_evaluation.cpp test_results_csv.cpp test_tracking_csv.cpp test_csv.cpp test_file_io.cpp test_locale.cpp test_check.cpp
  LABELS core)
