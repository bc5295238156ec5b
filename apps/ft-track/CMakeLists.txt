facetrack_add_app(NAME ft-track SOURCES main.cpp images.cpp video.cpp
  DEPS OpenMP::OpenMP_CXX opencv_imgcodecs opencv_imgproc opencv_videoio opencv_highgui)
