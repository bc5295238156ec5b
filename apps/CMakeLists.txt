# The tools' private library: the runner (run_tool), output checks, staged outputs, video files
# and the side-by-side video. ft_tool_support (apps/support) holds what the benchmarks share.
add_library(ft_app_common STATIC common/app_common.cpp common/side_by_side.cpp common/video_files.cpp
                                common/staged_outputs.cpp common/retarget_options.cpp)
target_include_directories(ft_app_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_link_libraries(ft_app_common PUBLIC ft_tool_support facetrack::facetrack opencv_videoio
                                    PRIVATE opencv_imgproc opencv_imgcodecs)
target_compile_options(ft_app_common PRIVATE -Wall -Wextra -Wpedantic)

add_subdirectory(ft-train)
add_subdirectory(ft-inspect)
add_subdirectory(ft-track)
add_subdirectory(ft-eval)
add_subdirectory(ft-train-prior)
add_subdirectory(ft-retarget)
