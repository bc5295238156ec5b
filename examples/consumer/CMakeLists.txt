# A program outside the facetrack tree that uses the installed package:
#   cmake -S examples/consumer -B build-consumer -DCMAKE_PREFIX_PATH=<install prefix>
cmake_minimum_required(VERSION 3.16)
project(facetrack_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(facetrack 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE facetrack::facetrack)
