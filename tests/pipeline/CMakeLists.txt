raslam_add_gtest(pipeline_test SOURCES pipeline_test.cpp LIBRARIES raslam::pipeline raslam::sim raslam::eval raslam::io)
raslam_add_gtest(fault_test SOURCES fault_test.cpp LIBRARIES raslam::pipeline raslam::sim raslam::eval)
raslam_add_gtest(localize_test SOURCES localize_test.cpp LIBRARIES raslam::pipeline raslam::sim raslam::eval raslam::io raslam::grid
  raslam::map_io)
raslam_add_gtest(slam_test SOURCES slam_test.cpp LIBRARIES raslam::pipeline raslam::sim)
raslam_add_gtest(config_fields_test SOURCES config_fields_test.cpp LIBRARIES raslam::pipeline)
target_compile_definitions(config_fields_test PRIVATE RASLAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
