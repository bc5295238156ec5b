facetrack_add_library(NAME facetrack_core
  SOURCES check.cpp geometry.cpp geometry3d.cpp landmarks.cpp image.cpp dataset.cpp model_file.cpp results_csv.cpp evaluation.cpp tracking_csv.cpp
  PUBLIC_DEPS Eigen3::Eigen opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs ZLIB::ZLIB)
