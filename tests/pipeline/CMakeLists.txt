raslam_add_gtest(pipeline_test SOURCES pipeline_test.cpp LIBRARIES raslam::pipeline raslam::sim raslam::eval raslam::io)
raslam_add_gtest(fault_test SOURCES fault_test.cpp LIBRARIES raslam::pipeline raslam::sim raslam::eval)
raslam_add_gtest(localize_test SOURCES localize_test.cpp LIBRARIES raslam::pipeline raslam::sim raslam::eval raslam::io raslam::grid)
raslam_add_gtest(slam_test SOURCES slam_test.cpp LIBRARIES raslam::pipeline raslam::sim)
