# Benchmarks print the figures quoted in docs/results.md (each names its command there). They
# link the libraries and ft_tool_support (apps/support: the option binding and the line plot),
# not the tools' private ft_app_common.
add_executable(bench_shape_model bench_shape_model.cpp)
target_link_libraries(bench_shape_model PRIVATE ft_tool_support facetrack::facetrack)

add_executable(bench_fit bench_fit.cpp)
target_link_libraries(bench_fit PRIVATE ft_tool_support facetrack::facetrack)

# The peers facetrack is compared with. dlib: Debian's libdlib-dev (found with the libraries'
# dependencies: facetrack_track runs its HOG detector), and libdlib-data for its 68-point model
# (/usr/share/dlib/shape_predictor_68_face_landmarks.dat).
add_library(dlib_peer STATIC dlib_peer.cpp)
target_link_libraries(dlib_peer PUBLIC facetrack::facetrack dlib::dlib)
add_executable(peer_dlib peer_dlib.cpp)
target_link_libraries(peer_dlib PRIVATE dlib_peer CLI11::CLI11 opencv_imgcodecs)
target_compile_options(peer_dlib PRIVATE -Wall -Wextra -Wpedantic)
add_executable(peer_dlib_train peer_dlib_train.cpp)
target_link_libraries(peer_dlib_train PRIVATE dlib_peer CLI11::CLI11 OpenMP::OpenMP_CXX opencv_imgcodecs)
target_compile_options(peer_dlib_train PRIVATE -Wall -Wextra -Wpedantic)
add_executable(bench_retarget bench_retarget.cpp)
target_link_libraries(bench_retarget PRIVATE ft_tool_support facetrack::facetrack)

# The face detector's stages on a list of labelled images: faces found, time per image, and the
# HOG fallback's box against the frontal cascade's. It reads the private HOG detector's header.
add_executable(bench_detector bench_detector.cpp)
target_include_directories(bench_detector PRIVATE ${PROJECT_SOURCE_DIR}/src/track)
target_link_libraries(bench_detector PRIVATE ft_tool_support facetrack::facetrack dlib::dlib)

add_executable(bench_video bench_video.cpp)
find_package(Threads REQUIRED)
target_link_libraries(bench_video PRIVATE ft_tool_support dlib_peer OpenMP::OpenMP_CXX opencv_videoio Threads::Threads)

add_executable(bench_animation_video bench_animation_video.cpp)
target_link_libraries(bench_animation_video PRIVATE facetrack::facetrack CLI11::CLI11)

# The live output's latency (capture to VMC bundle sent), with the tests' loopback receiver.
add_executable(bench_live_latency bench_live_latency.cpp)
target_link_libraries(bench_live_latency PRIVATE ft_tool_support facetrack::facetrack opencv_videoio Threads::Threads
                                                 ${LIBLO_LIBRARY})
target_include_directories(bench_live_latency PRIVATE ${PROJECT_SOURCE_DIR}/tests/support ${LIBLO_INCLUDE_DIR})
# The hot stages one by one (Google Benchmark), so that a regression in one shows up by itself.
# It reads two private headers (the cross-correlation and the texture term) as the tests do.
find_package(benchmark REQUIRED)
add_executable(bench_stages bench_stages.cpp)
target_include_directories(bench_stages PRIVATE ${PROJECT_SOURCE_DIR}/src/patches ${PROJECT_SOURCE_DIR}/src/fit)
target_link_libraries(bench_stages PRIVATE ft_tool_support facetrack::facetrack benchmark::benchmark OpenMP::OpenMP_CXX
                                           opencv_videoio)
