#include "raslam/core/frame.hpp"

namespace raslam {

FeatureObservation GivenRadius(const FeatureObservation& o, double radius_meters, double radius_variance) {
  const double total = o.radius_variance + radius_variance;
  if (!(o.radius_variance > 0.0) || !(total > 0.0)) return o;
  FeatureObservation given = o;
  const Eigen::Vector2d gain = o.center_radius_covariance / total;
  given.center_robot += gain * (radius_meters - o.radius_meters);
  given.covariance -= gain * o.center_radius_covariance.transpose();
  given.covariance = 0.5 * (given.covariance + given.covariance.transpose()).eval();
  given.radius_meters = radius_meters;
  given.radius_variance = 0.0;  // the radius is now the given one, not measured here
  given.center_radius_covariance.setZero();
  return given;
}

PoseGaussian RegisteredPose(const Frame& frame) {
  return Compose(PoseGaussian{frame.previous_map_from_robot->mean, Eigen::Matrix3d::Zero()}, frame.increment);
}

}  // namespace raslam
