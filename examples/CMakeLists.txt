# Narrated walkthroughs, numbered in reading order. They link the umbrella target like any user.
foreach(example 01_scan_matching 02_run_log 03_pose_graph 04_pcd_trees 05_carmen_to_pcd 06_pcd_slam 07_custom_stage)
  add_executable(raslam_example_${example} ${example}.cpp)
  target_compile_options(raslam_example_${example} PRIVATE ${RASLAM_WARNING_FLAGS})
  target_link_libraries(raslam_example_${example} PRIVATE raslam::raslam)
  set_target_properties(raslam_example_${example} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
endforeach()
# Example 01 reads its default scans from the source tree.
target_compile_definitions(raslam_example_01_scan_matching PRIVATE RASLAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Example 04 reads its scan with PCL's own PCD reader, as a PCL program would.
target_link_libraries(raslam_example_04_pcd_trees PRIVATE pcl_io pcl_common)
