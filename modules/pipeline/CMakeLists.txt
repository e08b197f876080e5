find_package(yaml-cpp REQUIRED)
raslam_add_module(pipeline
  SOURCES src/stages.cpp src/grid_stages.cpp src/localization_stages.cpp src/runner.cpp src/slam.cpp src/outputs.cpp src/config.cpp
  PUBLIC_DEPS raslam::core raslam::registration raslam::grid raslam::gpf raslam::relocalization raslam::ramf raslam::features raslam::loop_closure raslam::io
  PRIVATE_DEPS raslam::map_io yaml-cpp)
