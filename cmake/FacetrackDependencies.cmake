# Third-party packages, all from Debian 12. Why each one is here: docs/dependencies.md.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs objdetect videoio highgui)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(ZLIB REQUIRED)
# facetrack_track: dlib's HOG face detector, the FaceDetector's fallback (Debian's libdlib-dev);
# the benchmarks also run its 68-point predictor as the peer.
find_package(dlib REQUIRED)
# std::thread: ft-track's camera reader and benchmarks.
find_package(Threads REQUIRED)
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
# facetrack_live: the VMC protocol's OSC bundles over UDP (liblo). Debian ships no CMake package
# for it, so it is found like liblinear; the installed export names the library's path.
find_path(LIBLO_INCLUDE_DIR lo/lo.h REQUIRED)
find_library(LIBLO_LIBRARY NAMES lo REQUIRED)
