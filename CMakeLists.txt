cmake_minimum_required(VERSION 3.16)
project(raslam VERSION 0.1.0 LANGUAGES C CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type (default Release)" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

option(RASLAM_BUILD_TESTS "Build the GoogleTest suite" ON)
option(RASLAM_BUILD_EXAMPLES "Build the example walkthroughs" ON)
option(RASLAM_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(RASLAM_BUILD_FUZZERS "Build the libFuzzer harnesses of fuzz/ (clang only; instruments everything)" OFF)
option(RASLAM_WARNINGS_AS_ERRORS "Compile our code with -Werror (CI's build does)" OFF)
# Writes build/compile_commands.json, which scripts/check_style's clang-tidy reads.
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# The warnings of every target of ours (libraries, tool, examples, tests, fuzzers).
set(RASLAM_WARNING_FLAGS -Wall -Wextra)
if(RASLAM_WARNINGS_AS_ERRORS)
  list(APPEND RASLAM_WARNING_FLAGS -Werror)
endif()

include(GNUInstallDirs)
include(cmake/RaslamSanitizers.cmake)
include(cmake/RaslamModule.cmake)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(ZLIB REQUIRED)
# PCL's config prints a lot and, asked for everything, drags VTK; ask for what we link.
find_package(PCL 1.10 REQUIRED COMPONENTS common io search kdtree registration filters sample_consensus)
find_package(octomap REQUIRED)
find_package(Threads REQUIRED)

add_subdirectory(modules/core)
add_subdirectory(modules/io)
add_subdirectory(modules/sim)
add_subdirectory(modules/registration)
add_subdirectory(modules/features)
add_subdirectory(modules/grid)
add_subdirectory(modules/gpf)
add_subdirectory(modules/relocalization)
add_subdirectory(modules/ramf)
add_subdirectory(modules/eval)
add_subdirectory(modules/loop_closure)
add_subdirectory(modules/map_io)
add_subdirectory(modules/pipeline)

# File formats stay at the edge: no algorithm module links io or map_io (the modules above them,
# pipeline and the tools, do).
foreach(module grid ramf loop_closure registration features gpf relocalization eval sim)
  get_target_property(module_links raslam_${module} LINK_LIBRARIES)
  foreach(edge raslam::io raslam::map_io)
    if(edge IN_LIST module_links)
      message(FATAL_ERROR "raslam::${module} links ${edge}: file formats belong in io and map_io")
    endif()
  endforeach()
endforeach()

# Umbrella target: everything, through <raslam/raslam.hpp>.
add_library(raslam INTERFACE)
add_library(raslam::raslam ALIAS raslam)
target_include_directories(raslam INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(raslam INTERFACE
  raslam::core raslam::io raslam::sim raslam::registration raslam::eval raslam::pipeline
  raslam::grid
  raslam::gpf
  raslam::relocalization
  raslam::features
  raslam::ramf
  raslam::loop_closure
  raslam::map_io)
install(TARGETS raslam EXPORT raslamTargets)
install(DIRECTORY include/raslam DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

add_subdirectory(tools/raslam)

if(RASLAM_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()

if(RASLAM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(RASLAM_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()

# Package config so another project can find_package(raslam) and link raslam::raslam.
include(CMakePackageConfigHelpers)
install(EXPORT raslamTargets NAMESPACE raslam:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/raslam)
configure_package_config_file(cmake/raslamConfig.cmake.in
  ${PROJECT_BINARY_DIR}/raslamConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/raslam)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/raslamConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/raslamConfig.cmake ${PROJECT_BINARY_DIR}/raslamConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/raslam)
