raslam_add_module(io
  SOURCES
    src/atomic_file.cpp
    src/carmen_reader.cpp src/carmen_writer.cpp src/line_reader.cpp
    src/pcd_directory_reader.cpp src/pcd_scan.cpp
    src/staged_outputs.cpp src/trajectory_io.cpp
    src/victoria_park_reader.cpp
  PUBLIC_DEPS raslam::core
  PRIVATE_DEPS ZLIB::ZLIB pcl_io pcl_common)
