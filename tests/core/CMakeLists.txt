raslam_add_gtest(core_test SOURCES pose2_test.cpp frame_test.cpp LIBRARIES raslam::core)
