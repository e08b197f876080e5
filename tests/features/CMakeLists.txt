raslam_add_gtest(features_test SOURCES tree_extractor_test.cpp
  LIBRARIES raslam::features raslam::sim pcl_io pcl_common)

# Not a test: regenerates the PCD fixtures of features_test (tests/data/features) from the
# simulator's ray casting.
add_executable(make_tree_fixtures make_tree_fixtures.cpp)
target_compile_options(make_tree_fixtures PRIVATE -Wall -Wextra)
target_link_libraries(make_tree_fixtures PRIVATE raslam::sim pcl_io pcl_common)
set_target_properties(make_tree_fixtures PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
