#pragma once

#include <limits>
#include <optional>

#include <Eigen/Core>

#include "raslam/core/pose2.hpp"

namespace raslam::registration {

/// Wheel-odometry noise: the standard deviation of each component of an increment grows with the
/// distance driven and the angle turned, plus a floor for standing still.
struct OdometryNoiseOptions {
  double translation_stddev_per_meter = 0.1;           ///< metres of error per metre driven
  double translation_stddev_per_radian_meters = 0.02;  ///< metres of error per radian turned
  double rotation_stddev_per_meter_radians = 0.05;     ///< radians of error per metre driven
  double rotation_stddev_per_radian = 0.1;             ///< radians of error per radian turned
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

/// (μa − μb)ᵀ (Σa + Σb)⁻¹ (μa − μb) of two independent estimates of the same increment, the
/// heading difference wrapped to (−π, π]: how far apart they are for their uncertainties (χ²
/// with 3 degrees of freedom when both are right).
double MahalanobisSquared(const PoseGaussian& a, const PoseGaussian& b);

/// The weakest direction of the translation part of a pose covariance (a unit vector in the
/// covariance's frame) when the match it describes is degenerate there: its standard deviation
/// is above `max_stddev_meters`, or more than `max_anisotropy` times the strongest direction's
/// (0 = that test off). A point-to-line match in a bare corridor claims information along the
/// axis from the noise of the wall normals, so the ratio finds a corridor where the absolute
/// figure does not. nullopt when neither test fires.
std::optional<Eigen::Vector2d> DegenerateTranslationAxis(
    const Eigen::Matrix3d& covariance, double max_anisotropy,
    double max_stddev_meters = std::numeric_limits<double>::infinity());

/// Adds `variance_square_meters` to `covariance` along the translation direction `axis` (unit):
/// what a degenerate match says along its axis is then as good as nothing.
void FreeTranslationAxis(const Eigen::Vector2d& axis, double variance_square_meters, Eigen::Matrix3d* covariance);

}  // namespace raslam::registration
