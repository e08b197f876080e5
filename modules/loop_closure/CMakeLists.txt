raslam_add_module(loop_closure
  SOURCES src/pose_graph.cpp src/initialization.cpp src/g2o_io.cpp src/block_ordering.cpp src/loop_closer.cpp src/seen_walls.cpp
  PUBLIC_DEPS raslam::core raslam::registration
  PRIVATE_DEPS raslam::io)
