raslam_add_gtest(sim_test SOURCES simulator_test.cpp world_family_test.cpp LIBRARIES raslam::sim)
