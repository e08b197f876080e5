raslam_add_gtest(grid_test SOURCES occupancy_grid_test.cpp likelihood_field_matcher_test.cpp
  LIBRARIES raslam::grid raslam::gpf raslam::sim)

# Not a test: times InsertScan on the simulator and on the real ACES logs.
add_executable(grid_insert_benchmark grid_insert_benchmark.cpp)
target_compile_options(grid_insert_benchmark PRIVATE -Wall -Wextra)
target_link_libraries(grid_insert_benchmark PRIVATE raslam::grid raslam::map_io raslam::sim raslam::io
  raslam_test_support)
set_target_properties(grid_insert_benchmark PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
