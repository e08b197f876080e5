raslam_add_module(eval
  SOURCES src/relation_metric.cpp
  PUBLIC_DEPS raslam::core)
