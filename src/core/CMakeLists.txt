facetrack_add_library(NAME facetrack_core
  SOURCES check.cpp error.cpp file_error.cpp input_file.cpp output_file.cpp interrupt_cleanup.cpp byte_io.cpp model_file.cpp
          geometry.cpp geometry3d.cpp landmarks.cpp label_offset.cpp image.cpp dataset.cpp evaluation.cpp csv.cpp results_csv.cpp tracking_csv.cpp
  PUBLIC_DEPS Eigen3::Eigen opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs ZLIB::ZLIB OpenMP::OpenMP_CXX)
