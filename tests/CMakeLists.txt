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

# raslam_add_gtest(<name> SOURCES <sources...> LIBRARIES <libraries...> [PROPERTIES <ctest properties...>])
# PROPERTIES go on every test of the executable (a fixture it needs, its environment).
function(raslam_add_gtest name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBRARIES;PROPERTIES" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_compile_options(${name} PRIVATE ${RASLAM_WARNING_FLAGS})
  target_link_libraries(${name} PRIVATE raslam_test_support GTest::gtest_main ${ARG_LIBRARIES})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
  if(ARG_PROPERTIES)
    gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST NO_PRETTY_VALUES PROPERTIES ${ARG_PROPERTIES})
  else()
    gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST NO_PRETTY_VALUES)
  endif()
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
add_subdirectory(map_io)
add_subdirectory(pipeline)
add_subdirectory(tools)
add_subdirectory(fuzz)
if(RASLAM_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()

# Installs this build tree into a temporary prefix, then builds and runs tests/install/consumer
# against it: find_package(raslam) + raslam::raslam from outside the tree.
add_test(NAME install_consumer
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/run_consumer_test.sh ${PROJECT_BINARY_DIR})
set_tests_properties(install_consumer PROPERTIES LABELS install TIMEOUT 900)

# .ci/run stops at a failing step (setup, build, the suite) and requires the real data itself;
# a missing data folder fails a real-data test where required and skips it otherwise.
add_test(NAME ci_run_stops_at_a_failing_step
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/ci/ci_run_test.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/tests)
set_tests_properties(ci_run_stops_at_a_failing_step PROPERTIES LABELS ci TIMEOUT 300)
