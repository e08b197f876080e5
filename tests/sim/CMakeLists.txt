raslam_add_gtest(sim_test SOURCES simulator_test.cpp LIBRARIES raslam::sim)
