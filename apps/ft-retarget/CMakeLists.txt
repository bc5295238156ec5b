facetrack_add_app(NAME ft-retarget SOURCES main.cpp retarget_csv.cpp DEPS opencv_videoio opencv_imgproc)
