#include "raslam/grid/likelihood_field_matcher.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <stdexcept>

namespace raslam::grid {
namespace {

// Distance and its gradient at p, bilinear between the four surrounding cell centres.
bool Field(const OccupancyGrid& grid, const Eigen::Vector2d& p, double* d,
           Eigen::Vector2d* gradient) {
  const double h = grid.options().resolution_meters;
  const double truncation = grid.options().likelihood_max_distance_meters;
  // Cell centres sit at (i + 0.5) h in the map frame, as OctoMap's keys put them.
  const double fx = (p.x() - 0.5 * h) / h, fy = (p.y() - 0.5 * h) / h;
  const double x0 = std::floor(fx), y0 = std::floor(fy);
  const double tx = fx - x0, ty = fy - y0;
  const double ax = (x0 + 0.5) * h, ay = (y0 + 0.5) * h;
  const double d00 = grid.DistanceToObstacleMeters({ax, ay});
  const double d10 = grid.DistanceToObstacleMeters({ax + h, ay});
  const double d01 = grid.DistanceToObstacleMeters({ax, ay + h});
  const double d11 = grid.DistanceToObstacleMeters({ax + h, ay + h});
  if (d00 >= truncation && d10 >= truncation && d01 >= truncation && d11 >= truncation)
    return false;
  *d = (1 - tx) * (1 - ty) * d00 + tx * (1 - ty) * d10 + (1 - tx) * ty * d01 + tx * ty * d11;
  gradient->x() = ((1 - ty) * (d10 - d00) + ty * (d11 - d01)) / h;
  gradient->y() = ((1 - tx) * (d01 - d00) + tx * (d11 - d10)) / h;
  return true;
}

}  // namespace

LikelihoodFieldMatcher::LikelihoodFieldMatcher(const LikelihoodFieldMatcherOptions& options)
    : options_(options) {
  if (options.max_iterations < 1)
    throw std::invalid_argument("LikelihoodFieldMatcherOptions.max_iterations must be >= 1");
  if (!(options.huber_meters > 0.0))
    throw std::invalid_argument("LikelihoodFieldMatcherOptions.huber_meters must be > 0");
  if (options.min_points < 3)
    throw std::invalid_argument("LikelihoodFieldMatcherOptions.min_points must be >= 3");
  if (!(options.max_correction_meters > 0.0))
    throw std::invalid_argument("LikelihoodFieldMatcherOptions.max_correction_meters must be > 0");
  if (!(options.max_correction_radians > 0.0))
    throw std::invalid_argument("LikelihoodFieldMatcherOptions.max_correction_radians must be > 0");
}

LikelihoodFieldMatch LikelihoodFieldMatcher::Match(const OccupancyGrid& grid,
                                                   const Points& points_robot,
                                                   const Pose2& start) const {
  LikelihoodFieldMatch result;
  result.map_from_robot = start;
  Pose2 pose = start;
  double sum_distance = 0.0;
  for (int step = 0; step < options_.max_iterations; ++step) {
    const double c = std::cos(pose.theta()), s = std::sin(pose.theta());
    Eigen::Matrix3d hessian = Eigen::Matrix3d::Zero();
    Eigen::Vector3d gradient_sum = Eigen::Vector3d::Zero();
    std::size_t used = 0;
    sum_distance = 0.0;
    for (const Eigen::Vector2f& p : points_robot) {
      const Eigen::Vector2d q(c * p.x() - s * p.y() + pose.x(), s * p.x() + c * p.y() + pose.y());
      double d;
      Eigen::Vector2d g;
      if (!Field(grid, q, &d, &g)) continue;
      const Eigen::Vector3d jacobian(
          g.x(), g.y(), g.x() * (-s * p.x() - c * p.y()) + g.y() * (c * p.x() - s * p.y()));
      const double weight = d <= options_.huber_meters ? 1.0 : options_.huber_meters / d;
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
    hessian.diagonal() += Eigen::Vector3d::Constant(1e-6 * hessian.trace() + 1e-9);
    const Eigen::Vector3d delta = -hessian.ldlt().solve(gradient_sum);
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
  return result;
}

}  // namespace raslam::grid
