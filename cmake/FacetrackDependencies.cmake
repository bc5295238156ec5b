# Third-party packages, all from Debian 12. Why each one is here: docs/dependencies.md.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs objdetect videoio highgui)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(ZLIB REQUIRED)
if(FACETRACK_BUILD_APPS OR FACETRACK_BUILD_BENCHMARKS)
  find_package(CLI11 REQUIRED)
endif()
if(FACETRACK_BUILD_TESTS)
  find_package(Catch2 2 REQUIRED)
endif()
# facetrack_retarget: the Ceres retargeter, glTF avatars (tinygltf, Debian's shared build) and
# the EM of the animation prior (OpenCV ml); ft-retarget reads and writes videos (videoio).
find_package(Ceres 2 REQUIRED)
find_package(TinyGLTF REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS ml videoio)
