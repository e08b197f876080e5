# raslam_add_gtest takes one source; the others are added to the same executable.
raslam_add_gtest(io_test carmen_reader_test.cpp raslam::io ZLIB::ZLIB)
target_sources(io_test PRIVATE trajectory_io_test.cpp atomic_file_test.cpp pcd_scan_test.cpp)
