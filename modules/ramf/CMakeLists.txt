raslam_add_module(ramf
  SOURCES src/feature_map.cpp
  PUBLIC_DEPS raslam::core
  PRIVATE_DEPS FLANN::FLANN)
