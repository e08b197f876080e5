raslam_add_gtest(sim_test simulator_test.cpp raslam::sim)
