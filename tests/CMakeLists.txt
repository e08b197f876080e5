find_package(GTest REQUIRED)
include(GoogleTest)

# Tests that need the real logs read RASLAM_DATA at run time; this is the default when it is unset.
set(RASLAM_DEFAULT_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data")

add_library(raslam_test_support STATIC support/test_support.cpp)
target_include_directories(raslam_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(raslam_test_support PUBLIC raslam::core GTest::gtest)
target_compile_definitions(raslam_test_support PRIVATE
  RASLAM_DEFAULT_DATA_DIR="${RASLAM_DEFAULT_DATA_DIR}"
  RASLAM_TEST_FIXTURE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  RASLAM_DEFAULT_BIN_DIR="${PROJECT_BINARY_DIR}/bin")

# raslam_add_gtest(<name> SOURCES <sources...> LIBRARIES <libraries...>)
function(raslam_add_gtest name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBRARIES" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_compile_options(${name} PRIVATE -Wall -Wextra)
  target_link_libraries(${name} PRIVATE raslam_test_support GTest::gtest_main ${ARG_LIBRARIES})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST)
endfunction()

add_subdirectory(core)
add_subdirectory(io)
add_subdirectory(sim)
add_subdirectory(eval)
add_subdirectory(registration)
add_subdirectory(features)
add_subdirectory(grid)
add_subdirectory(ramf)
add_subdirectory(gpf)
add_subdirectory(relocalization)
add_subdirectory(loop_closure)
add_subdirectory(pipeline)
add_subdirectory(tools)
if(RASLAM_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()

# Installs this build tree into a temporary prefix, then builds and runs tests/install/consumer
# against it: find_package(raslam) + raslam::raslam from outside the tree.
add_test(NAME install_consumer
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/run_consumer_test.sh ${PROJECT_BINARY_DIR})
set_tests_properties(install_consumer PROPERTIES LABELS install TIMEOUT 900)
