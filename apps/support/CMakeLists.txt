# What the tools (apps/) and the benchmarks share: the option binding (cli_options) and the
# line plot of their figures. The tools' own runner, output checks and video writers are
# apps/common (ft_app_common), which the benchmarks do not link.
add_library(ft_tool_support STATIC cli_options.cpp line_plot.cpp)
target_include_directories(ft_tool_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ft_tool_support PUBLIC facetrack::facetrack CLI11::CLI11 PRIVATE opencv_imgproc opencv_imgcodecs)
target_compile_options(ft_tool_support PRIVATE -Wall -Wextra -Wpedantic)
