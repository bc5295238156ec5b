facetrack_add_library(NAME facetrack_track
  SOURCES face_detector.cpp hog_face_detector.cpp face_initialiser.cpp face_model.cpp face_model_training.cpp face_model_report.cpp image_aligner.cpp drawing.cpp head_pose.cpp
          tracker.cpp profile_views.cpp start_regressor.cpp landmark_refiner.cpp landmark_refiner_training.cpp
  PUBLIC_DEPS facetrack_fit facetrack_patches facetrack_models facetrack_core opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs opencv_objdetect dlib::dlib OpenMP::OpenMP_CXX)
# Where the shipped model lives in the source tree (the build-tree fallback of default_model_path).
target_compile_definitions(facetrack_track PRIVATE FACETRACK_SOURCE_MODEL_DIR="${PROJECT_SOURCE_DIR}/models")
