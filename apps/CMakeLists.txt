add_library(ft_app_common STATIC common/app_common.cpp)
target_include_directories(ft_app_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_link_libraries(ft_app_common PUBLIC facetrack::facetrack)

add_subdirectory(ft-train)
add_subdirectory(ft-inspect)
