#include "raslam/grid/likelihood_field_matcher.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <stdexcept>

namespace raslam::grid {

LikelihoodFieldMatcher::LikelihoodFieldMatcher(const LikelihoodFieldMatcherOptions& options) : options_(options) {
  if (options.max_iterations < 1)
    throw std::invalid_argument("LikelihoodFieldMatcherOptions.max_iterations must be >= 1");
  if (!(options.sigma_meters > 0.0))
    throw std::invalid_argument("LikelihoodFieldMatcherOptions.sigma_meters must be > 0");
  if (!(options.huber_meters > 0.0))
    throw std::invalid_argument("LikelihoodFieldMatcherOptions.huber_meters must be > 0");
  if (options.min_points < 3) throw std::invalid_argument("LikelihoodFieldMatcherOptions.min_points must be >= 3");
  if (!(options.max_correction_meters > 0.0))
    throw std::invalid_argument("LikelihoodFieldMatcherOptions.max_correction_meters must be > 0");
  if (!(options.max_correction_radians > 0.0))
    throw std::invalid_argument("LikelihoodFieldMatcherOptions.max_correction_radians must be > 0");
}

LikelihoodFieldMatch LikelihoodFieldMatcher::Match(const OccupancyGrid& grid, const Points& points_robot,
                                                   const Pose2& start, const PoseGaussian* prior) const {
  LikelihoodFieldMatch result;
  result.map_from_robot = start;
  Eigen::Matrix3d prior_information = Eigen::Matrix3d::Zero();
  if (prior) {
    const Eigen::LDLT<Eigen::Matrix3d> factor(prior->covariance);
    if (factor.info() != Eigen::Success || !factor.isPositive() || !(factor.vectorD().minCoeff() > 0.0))
      throw std::invalid_argument("LikelihoodFieldMatcher::Match: prior covariance is not positive definite");
    prior_information = factor.solve(Eigen::Matrix3d::Identity());
  }
  const double inverse_variance = 1.0 / (options_.sigma_meters * options_.sigma_meters);
  const double huber = options_.huber_meters;
  Pose2 pose = start;
  double sum_distance = 0.0;
  Eigen::Matrix3d hessian = Eigen::Matrix3d::Zero();
  for (int step = 0; step < options_.max_iterations; ++step) {
    const double c = std::cos(pose.theta()), s = std::sin(pose.theta());
    hessian.setZero();
    Eigen::Vector3d gradient_sum = Eigen::Vector3d::Zero();
    std::size_t used = 0;
    sum_distance = 0.0;
    for (const Eigen::Vector2f& p : points_robot) {
      const Eigen::Vector2d q = endpoint_model::Place(p, c, s, pose.x(), pose.y());
      Eigen::Vector2d g;
      const double d = grid.EndpointDistanceMeters(q, &g);
      if (g.x() == 0.0 && g.y() == 0.0) continue;  // unknown or truncated: no information
      const Eigen::Vector3d jacobian(g.x(), g.y(), g.x() * (-s * p.x() - c * p.y()) + g.y() * (c * p.x() - s * p.y()));
      const double weight = endpoint_model::Weight(d, huber, inverse_variance);
      hessian += weight * jacobian * jacobian.transpose();
      gradient_sum += weight * d * jacobian;
      sum_distance += d;
      ++used;
    }
    result.points_used = used;
    if (used < options_.min_points) {
      result.failure = "too few points near the map";
      return result;
    }
    if (prior) {
      const Eigen::Vector3d r(pose.x() - prior->mean.x(), pose.y() - prior->mean.y(),
                              NormalizeAngle(pose.theta() - prior->mean.theta()));
      hessian += prior_information;
      gradient_sum += prior_information * r;
    }
    Eigen::Matrix3d damped = hessian;
    damped.diagonal() += Eigen::Vector3d::Constant(1e-6 * hessian.trace() + 1e-9);
    const Eigen::Vector3d delta = -damped.ldlt().solve(gradient_sum);
    pose = Pose2::FromVector(pose.vector() + delta);
    result.iterations = step + 1;
    if (delta.head<2>().norm() < 1e-5 && std::abs(delta.z()) < 1e-6) break;
  }
  const Pose2 correction = Between(start, pose);
  if (correction.translation().norm() > options_.max_correction_meters ||
      std::abs(correction.theta()) > options_.max_correction_radians) {
    result.failure = "correction too large";
    return result;
  }
  result.accepted = true;
  result.map_from_robot = pose;
  result.mean_distance_meters = sum_distance / static_cast<double>(result.points_used);
  result.information = hessian;
  return result;
}

}  // namespace raslam::grid
