raslam_add_gtest(core_test pose2_test.cpp raslam::core)
