raslam_add_module(registration
  SOURCES src/icp_scan_matcher.cpp src/local_submap.cpp src/motion.cpp
  PUBLIC_DEPS raslam::core pcl_common
  PRIVATE_DEPS pcl_registration pcl_search pcl_kdtree)
