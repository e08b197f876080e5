# The PCD examples and example 07 run as a user runs them (the binaries of examples/), checked against the
# library on the same input.
raslam_add_gtest(examples_test SOURCES examples_test.cpp
  LIBRARIES raslam::io raslam::pipeline raslam::sim raslam::eval raslam::features)
add_dependencies(examples_test
  raslam_example_04_pcd_trees raslam_example_05_carmen_to_pcd raslam_example_06_pcd_slam
  raslam_example_07_custom_stage)

# docs/library.md's "Using the pieces from a PCL program" snippet: built and run with the two
# modules it names (the simulator makes its scans), and compared line by line with that file.
raslam_add_gtest(pcl_program_test SOURCES pcl_program_test.cpp
  LIBRARIES raslam::features raslam::registration raslam::sim pcl_common)
target_compile_definitions(pcl_program_test PRIVATE
  RASLAM_LIBRARY_DOC="${PROJECT_SOURCE_DIR}/docs/library.md"
  RASLAM_THIS_FILE="${CMAKE_CURRENT_SOURCE_DIR}/pcl_program_test.cpp")
