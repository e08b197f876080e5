raslam_add_gtest(global_localizer_test SOURCES global_localizer_test.cpp LIBRARIES raslam::relocalization raslam::sim)
