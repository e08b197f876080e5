#include "raslam/gpf/feature_likelihood_term.hpp"

#include <cmath>
#include <stdexcept>

#include <Eigen/Cholesky>
#include <Eigen/LU>

namespace raslam::gpf {

double FeatureLikelihoodTerm::ComputeLogLikelihood(const Pose2& map_from_robot) const {
  const Eigen::Matrix2d rotation = map_from_robot.rotation();
  double log_likelihood = 0.0;
  for (const FeatureMatch& m : matches_) {
    const Eigen::Vector2d innovation = rotation * m.observed_robot + map_from_robot.translation() - m.landmark_map;
    const Eigen::Matrix2d s = m.landmark_covariance + rotation * m.observation_covariance * rotation.transpose();
    log_likelihood -= 0.5 * innovation.dot(s.ldlt().solve(innovation));
  }
  return log_likelihood;
}

PoseGaussian FeatureLikelihoodTerm::Mode(const PoseGaussian& prior, int iterations) const {
  if (matches_.empty()) return prior;
  const Eigen::LDLT<Eigen::Matrix3d> prior_factor(prior.covariance);
  if (prior_factor.info() != Eigen::Success || !(prior_factor.vectorD().minCoeff() > 0.0))
    throw std::invalid_argument("FeatureLikelihoodTerm::Mode: prior covariance is not positive definite");
  const Eigen::Matrix3d prior_information = prior_factor.solve(Eigen::Matrix3d::Identity());
  Eigen::Vector3d x = prior.mean.vector();
  Eigen::Matrix3d hessian = prior_information;
  for (int step = 0; step < iterations; ++step) {
    const Eigen::Matrix2d rotation = Pose2(0.0, 0.0, x.z()).rotation();
    const Eigen::Matrix2d d_rotation = (Eigen::Matrix2d() << 0.0, -1.0, 1.0, 0.0).finished() * rotation;
    Eigen::Vector3d r_prior(x.x() - prior.mean.x(), x.y() - prior.mean.y(), NormalizeAngle(x.z() - prior.mean.theta()));
    hessian = prior_information;
    Eigen::Vector3d gradient = prior_information * r_prior;
    for (const FeatureMatch& m : matches_) {
      const Eigen::Vector2d innovation = rotation * m.observed_robot + x.head<2>() - m.landmark_map;
      Eigen::Matrix<double, 2, 3> jacobian;
      jacobian << Eigen::Matrix2d::Identity(), d_rotation * m.observed_robot;
      const Eigen::Matrix2d information =
          (m.landmark_covariance + rotation * m.observation_covariance * rotation.transpose()).inverse();
      hessian += jacobian.transpose() * information * jacobian;
      gradient += jacobian.transpose() * information * innovation;
    }
    const Eigen::Vector3d delta = -hessian.ldlt().solve(gradient);
    x += delta;
    if (delta.head<2>().norm() < 1e-6 && std::abs(delta.z()) < 1e-7) break;
  }
  PoseGaussian mode;
  mode.mean = Pose2::FromVector(x);
  mode.covariance = hessian.inverse();
  mode.covariance = 0.5 * (mode.covariance + mode.covariance.transpose()).eval();
  return mode;
}

}  // namespace raslam::gpf
