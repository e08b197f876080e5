#pragma once

#include <cmath>

#include "raslam/core/frame.hpp"
#include "raslam/core/pose2.hpp"
#include "raslam/ramf/feature_map.hpp"

namespace raslam::testing {

/// A tree trunk of `radius` seen at (x, y) in the robot frame, `sigma` (m) per axis.
inline FeatureObservation Observe(double x, double y, double sigma = 0.1, double radius = 0.2) {
  FeatureObservation o;
  o.center_robot = {x, y};
  o.range_meters = std::hypot(x, y);
  o.bearing_radians = std::atan2(y, x);
  o.radius_meters = radius;
  o.covariance = Eigen::Matrix2d::Identity() * sigma * sigma;
  return o;
}

/// A pose known exactly.
inline PoseGaussian ExactPose(double x = 0.0, double y = 0.0, double theta = 0.0) {
  return PoseGaussian{Pose2(x, y, theta), Eigen::Matrix3d::Zero()};
}

/// Landmarks confirmed on their second sighting, no fusion, no pose-noise floor.
inline ramf::FeatureMapOptions NoFusion() {
  ramf::FeatureMapOptions options;
  options.fusion_every_updates = 0;
  options.confirm_observations = 2;
  options.min_pose_stddev_meters = 0.0;
  options.min_pose_stddev_radians = 0.0;
  return options;
}

}  // namespace raslam::testing
