raslam_add_gtest(io_test
  SOURCES carmen_reader_test.cpp trajectory_io_test.cpp atomic_file_test.cpp pcd_scan_test.cpp
  LIBRARIES raslam::io ZLIB::ZLIB)
