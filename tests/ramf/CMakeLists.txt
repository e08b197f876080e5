raslam_add_gtest(ramf_test SOURCES feature_map_test.cpp feature_term_test.cpp LIBRARIES raslam::ramf raslam::gpf)
