raslam_add_module(relocalization
  SOURCES src/global_localizer.cpp src/map_tracker.cpp
  PUBLIC_DEPS raslam::core raslam::grid raslam::registration)
