raslam_add_module(relocalization
  SOURCES src/global_localizer.cpp
  PUBLIC_DEPS raslam::core raslam::grid)
