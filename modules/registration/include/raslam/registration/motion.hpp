#pragma once

#include "raslam/core/pose2.hpp"

namespace raslam::registration {

/// Wheel-odometry noise: the standard deviation of each component of an increment grows with the
/// distance driven and the angle turned, plus a floor for standing still.
struct OdometryNoiseOptions {
  double translation_stddev_per_meter = 0.1;        ///< metres of error per metre driven
  double translation_stddev_per_radian_meters = 0.02;  ///< metres of error per radian turned
  double rotation_stddev_per_meter_radians = 0.05;  ///< radians of error per metre driven
  double rotation_stddev_per_radian = 0.1;          ///< radians of error per radian turned
  double min_translation_stddev_meters = 0.01;
  double min_rotation_stddev_radians = 0.005;
};

/// Throws std::invalid_argument naming the offending field.
void Validate(const OdometryNoiseOptions& options);

/// The increment previous -> current from two odometry poses, with its covariance from `noise`.
PoseGaussian OdometryIncrement(const Pose2& odom_from_previous, const Pose2& odom_from_current,
                               const OdometryNoiseOptions& noise);

/// Information-weighted fusion of two independent Gaussian estimates of the same increment
/// (Lu & Milios 1997): Σ = (Σa⁻¹ + Σb⁻¹)⁻¹, μ = Σ (Σa⁻¹ μa + Σb⁻¹ μb), headings taken relative
/// to `a` so that the wrap at ±π does not matter.
PoseGaussian FuseIndependent(const PoseGaussian& a, const PoseGaussian& b);

}  // namespace raslam::registration
