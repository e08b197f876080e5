raslam_add_gtest(io_test
  SOURCES carmen_reader_test.cpp carmen_writer_test.cpp trajectory_io_test.cpp atomic_file_test.cpp pcd_scan_test.cpp
    pcd_directory_reader_test.cpp
    victoria_park_reader_test.cpp
  LIBRARIES raslam::io ZLIB::ZLIB)
# GCC 12 reports a false -Warray-bounds inside Eigen's SSE load of a Vector3f here (xmmintrin.h).
set_source_files_properties(trajectory_io_test.cpp PROPERTIES COMPILE_OPTIONS -Wno-array-bounds)
