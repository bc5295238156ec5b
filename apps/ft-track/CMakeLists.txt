facetrack_add_app(NAME ft-track SOURCES main.cpp DEPS OpenMP::OpenMP_CXX opencv_imgcodecs opencv_imgproc)
