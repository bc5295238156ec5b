add_library(ft_app_common STATIC common/app_common.cpp common/line_plot.cpp common/side_by_side.cpp
                                common/video_files.cpp common/retarget_options.cpp)
target_include_directories(ft_app_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_link_libraries(ft_app_common PUBLIC facetrack::facetrack opencv_videoio CLI11::CLI11 PRIVATE opencv_imgproc opencv_imgcodecs)

add_subdirectory(ft-train)
add_subdirectory(ft-inspect)
add_subdirectory(ft-track)
add_subdirectory(ft-eval)
add_subdirectory(ft-train-prior)
add_subdirectory(ft-retarget)
