raslam_add_module(eval
  SOURCES src/relation_metric.cpp src/absolute_trajectory_error.cpp
  PUBLIC_DEPS raslam::core)
