raslam_add_gtest(eval_test relation_metric_test.cpp raslam::eval)
