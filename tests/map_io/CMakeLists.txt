raslam_add_gtest(map_io_test
  SOURCES map_server_test.cpp octomap_bt_test.cpp map_png_test.cpp landmarks_csv_test.cpp g2o_test.cpp
  LIBRARIES raslam::map_io raslam::sim ZLIB::ZLIB)
# print_occupancy.hpp (tests/grid) and synthetic_graph.hpp (tests/loop_closure): the worlds of the
# modules whose types these files hold.
target_include_directories(map_io_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../grid
                                               ${CMAKE_CURRENT_SOURCE_DIR}/../loop_closure)
