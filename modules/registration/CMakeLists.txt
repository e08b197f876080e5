raslam_add_module(registration
  SOURCES src/icp_scan_matcher.cpp src/local_submap.cpp src/motion.cpp src/odometry_calibration.cpp src/motion_estimator.cpp
  PUBLIC_DEPS raslam::core pcl_common
  PRIVATE_DEPS pcl_registration pcl_search pcl_kdtree)
# GCC 12 reports a false -Warray-bounds inside Eigen's SSE load of a Vector3f, instantiated by
# PCL's ICP templates (the report points into xmmintrin.h, not at our code).
set_source_files_properties(src/icp_scan_matcher.cpp PROPERTIES COMPILE_OPTIONS -Wno-array-bounds)
