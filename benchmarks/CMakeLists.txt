# Benchmarks print the figures quoted in docs/results.md (each names its command there). They
# link the libraries and ft_tool_support (apps/support: the option binding and the line plot),
# not the tools' private ft_app_common.
add_executable(bench_shape_model bench_shape_model.cpp)
target_link_libraries(bench_shape_model PRIVATE ft_tool_support facetrack::facetrack)

add_executable(bench_fit bench_fit.cpp)
target_link_libraries(bench_fit PRIVATE ft_tool_support facetrack::facetrack)

# The peers facetrack is compared with. dlib: Debian's libdlib-dev, and libdlib-data for its
# 68-point model (/usr/share/dlib/shape_predictor_68_face_landmarks.dat).
find_package(dlib REQUIRED)
add_library(dlib_peer STATIC dlib_peer.cpp)
target_link_libraries(dlib_peer PUBLIC facetrack::facetrack dlib::dlib)
add_executable(peer_dlib peer_dlib.cpp)
target_link_libraries(peer_dlib PRIVATE dlib_peer CLI11::CLI11 opencv_imgcodecs)
target_compile_options(peer_dlib PRIVATE -Wall -Wextra -Wpedantic)
add_executable(bench_retarget bench_retarget.cpp)
target_link_libraries(bench_retarget PRIVATE ft_tool_support facetrack::facetrack)

add_executable(bench_video bench_video.cpp)
find_package(Threads REQUIRED)
target_link_libraries(bench_video PRIVATE ft_tool_support dlib_peer OpenMP::OpenMP_CXX opencv_videoio Threads::Threads)

add_executable(bench_animation_video bench_animation_video.cpp)
target_link_libraries(bench_animation_video PRIVATE facetrack::facetrack CLI11::CLI11)
