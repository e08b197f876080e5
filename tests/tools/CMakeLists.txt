raslam_add_gtest(cli_test SOURCES cli_test.cpp)
add_dependencies(cli_test raslam_cli)
