raslam_add_gtest(loop_closure_test
  SOURCES pose_graph_test.cpp initialization_test.cpp posegraph_data_test.cpp optimize_cli_test.cpp
  LIBRARIES raslam::loop_closure raslam::map_io)
add_dependencies(loop_closure_test raslam_cli)
raslam_add_gtest(loop_closer_test SOURCES loop_closer_test.cpp LIBRARIES raslam::loop_closure raslam::sim)
raslam_add_gtest(seen_walls_test SOURCES seen_walls_test.cpp LIBRARIES raslam::loop_closure raslam::sim)
