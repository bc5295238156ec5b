facetrack_add_app(NAME ft-eval SOURCES main.cpp evaluate.cpp fit_images.cpp report.cpp ced_plot.cpp
  DEPS OpenMP::OpenMP_CXX opencv_imgproc opencv_imgcodecs)
