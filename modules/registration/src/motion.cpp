#include "raslam/registration/motion.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>

namespace raslam::registration {

void Validate(const OdometryNoiseOptions& o) {
  const auto require_non_negative = [](double value, const char* field) {
    if (!(value >= 0.0)) throw std::invalid_argument(std::string("OdometryNoiseOptions.") + field + " must be >= 0");
  };
  require_non_negative(o.translation_stddev_per_meter, "translation_stddev_per_meter");
  require_non_negative(o.translation_stddev_per_radian_meters, "translation_stddev_per_radian_meters");
  require_non_negative(o.rotation_stddev_per_meter_radians, "rotation_stddev_per_meter_radians");
  require_non_negative(o.rotation_stddev_per_radian, "rotation_stddev_per_radian");
  if (!(o.min_translation_stddev_meters > 0.0))
    throw std::invalid_argument("OdometryNoiseOptions.min_translation_stddev_meters must be > 0");
  if (!(o.min_rotation_stddev_radians > 0.0))
    throw std::invalid_argument("OdometryNoiseOptions.min_rotation_stddev_radians must be > 0");
}

PoseGaussian OdometryIncrement(const Pose2& odom_from_previous, const Pose2& odom_from_current,
                               const OdometryNoiseOptions& noise) {
  PoseGaussian increment;
  increment.mean = Between(odom_from_previous, odom_from_current);
  const double distance = increment.mean.translation().norm();
  const double turn = std::abs(increment.mean.theta());
  const double translation_stddev =
      std::max(noise.min_translation_stddev_meters,
               noise.translation_stddev_per_meter * distance + noise.translation_stddev_per_radian_meters * turn);
  const double rotation_stddev =
      std::max(noise.min_rotation_stddev_radians,
               noise.rotation_stddev_per_meter_radians * distance + noise.rotation_stddev_per_radian * turn);
  increment.covariance = Eigen::Vector3d(translation_stddev * translation_stddev,
                                         translation_stddev * translation_stddev, rotation_stddev * rotation_stddev)
                             .asDiagonal();
  return increment;
}

PoseGaussian FuseIndependent(const PoseGaussian& a, const PoseGaussian& b) {
  const Eigen::Matrix3d info_a = a.covariance.inverse();
  const Eigen::Matrix3d info_b = b.covariance.inverse();
  PoseGaussian fused;
  fused.covariance = (info_a + info_b).inverse();
  Eigen::Vector3d mean_b = b.mean.vector();
  mean_b.z() = a.mean.theta() + NormalizeAngle(b.mean.theta() - a.mean.theta());
  const Eigen::Vector3d mean = fused.covariance * (info_a * a.mean.vector() + info_b * mean_b);  // Lu & Milios 1997
  fused.mean = Pose2::FromVector(mean);
  fused.covariance = 0.5 * (fused.covariance + fused.covariance.transpose());
  return fused;
}

double MahalanobisSquared(const PoseGaussian& a, const PoseGaussian& b) {
  Eigen::Vector3d difference = a.mean.vector() - b.mean.vector();
  difference.z() = NormalizeAngle(difference.z());
  const Eigen::Matrix3d sum = a.covariance + b.covariance;
  return difference.dot(sum.ldlt().solve(difference));
}

std::optional<Eigen::Vector2d> DegenerateTranslationAxis(const Eigen::Matrix3d& covariance, double max_anisotropy,
                                                         double max_stddev_meters) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> translation(covariance.topLeftCorner<2, 2>());
  // Eigenvalues come in increasing order: the last is the weakest direction.
  const double strong = std::max(translation.eigenvalues()(0), 0.0), weak = translation.eigenvalues()(1);
  const bool degenerate = weak > max_stddev_meters * max_stddev_meters ||
                          (max_anisotropy > 0.0 && weak > max_anisotropy * max_anisotropy * strong);
  if (!degenerate) return std::nullopt;
  return Eigen::Vector2d(translation.eigenvectors().col(1));
}

void FreeTranslationAxis(const Eigen::Vector2d& axis, double variance_square_meters, Eigen::Matrix3d* covariance) {
  covariance->topLeftCorner<2, 2>() += variance_square_meters * axis * axis.transpose();
}

}  // namespace raslam::registration
