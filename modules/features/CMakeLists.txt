# PCL's types appear in the public API (setInputCloud), so pcl_common is public; the public
# header itself only forward-declares them.
raslam_add_module(features
  SOURCES src/tree_extractor.cpp
  PUBLIC_DEPS raslam::core pcl_common
  PRIVATE_DEPS pcl_sample_consensus)
