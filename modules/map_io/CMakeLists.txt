# The file formats of a saved map, above the algorithm modules whose in-memory types they read and
# write: map_server PGM + YAML, OctoMap .bt and the map picture of a grid, landmarks.csv of a
# feature map, g2o of a pose graph.
find_package(yaml-cpp REQUIRED)
raslam_add_module(map_io
  SOURCES src/map_server.cpp src/octomap_bt.cpp
          src/map_png.cpp src/canvas.cpp src/bitmap_font.cpp src/png_encoder.cpp
          src/landmarks_csv.cpp src/g2o.cpp
  PUBLIC_DEPS raslam::core raslam::grid raslam::ramf raslam::loop_closure
  PRIVATE_DEPS raslam::io ZLIB::ZLIB yaml-cpp)
