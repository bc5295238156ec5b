facetrack_add_app(NAME ft-track SOURCES main.cpp images.cpp video.cpp frame_source.cpp one_pass_animation.cpp
  DEPS OpenMP::OpenMP_CXX Threads::Threads opencv_imgcodecs opencv_imgproc opencv_videoio opencv_highgui)
