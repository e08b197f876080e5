raslam_add_module(grid
  SOURCES src/occupancy_grid.cpp src/likelihood_field_matcher.cpp
  PUBLIC_DEPS raslam::core octomap)
