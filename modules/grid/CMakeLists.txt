raslam_add_module(grid
  SOURCES src/occupancy_grid.cpp src/map_export.cpp src/png_encoder.cpp src/likelihood_field_matcher.cpp
  PUBLIC_DEPS raslam::core octomap
  PRIVATE_DEPS raslam::io ZLIB::ZLIB)
