# A project outside raslam's tree that uses an installed raslam the way a user would:
# find_package(raslam) and link raslam::raslam, nothing else.
cmake_minimum_required(VERSION 3.16)
project(raslam_consumer LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(raslam REQUIRED)

add_executable(raslam_consumer main.cpp)
target_compile_options(raslam_consumer PRIVATE -Wall -Wextra)
target_link_libraries(raslam_consumer PRIVATE raslam::raslam)
