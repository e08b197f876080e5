# Narrated walkthroughs, numbered in reading order. They link the umbrella target like any user.
foreach(example 01_scan_matching 02_run_log 03_pose_graph)
  add_executable(raslam_example_${example} ${example}.cpp)
  target_compile_options(raslam_example_${example} PRIVATE -Wall -Wextra)
  target_link_libraries(raslam_example_${example} PRIVATE raslam::raslam)
  set_target_properties(raslam_example_${example} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
endforeach()
# Example 01 reads its default scans from the source tree.
target_compile_definitions(raslam_example_01_scan_matching PRIVATE RASLAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
