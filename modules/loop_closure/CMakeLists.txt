raslam_add_module(loop_closure
  SOURCES src/pose_graph.cpp src/initialization.cpp src/block_ordering.cpp src/loop_closer.cpp src/seen_walls.cpp
          src/map_corrector.cpp src/map_rebuild.cpp
  PUBLIC_DEPS raslam::core raslam::registration raslam::grid raslam::ramf
  PRIVATE_DEPS Threads::Threads)
