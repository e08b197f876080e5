raslam_add_gtest(registration_test SOURCES icp_scan_matcher_test.cpp planar_grid_search_test.cpp
  odometry_calibration_test.cpp motion_estimator_test.cpp
  LIBRARIES raslam::registration raslam::io pcl_search)

# Not a test: regenerates the PCD fixtures of registration_test from the simulator.
add_executable(make_registration_fixtures make_fixtures.cpp)
target_link_libraries(make_registration_fixtures PRIVATE raslam::sim raslam::io)
set_target_properties(make_registration_fixtures PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
