raslam_add_gtest(eval_test SOURCES relation_metric_test.cpp absolute_trajectory_error_test.cpp
  LIBRARIES raslam::eval)
