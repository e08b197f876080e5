raslam_add_gtest(cli_test SOURCES cli_test.cpp LIBRARIES raslam::io)
add_dependencies(cli_test raslam_cli)
