raslam_add_gtest(gpf_test SOURCES gpf_test.cpp LIBRARIES raslam::gpf)
