#include "raslam/gpf/grid_likelihood_term.hpp"

#include <stdexcept>

namespace raslam::gpf {

GridLikelihoodTerm::GridLikelihoodTerm(std::shared_ptr<const grid::OccupancyGrid> grid,
                                       const GridLikelihoodOptions& options)
    : grid_(std::move(grid)), options_(options) {
  if (!grid_) throw std::invalid_argument("GridLikelihoodTerm needs a grid");
  if (!(options.sigma_meters > 0.0)) throw std::invalid_argument("GridLikelihoodOptions.sigma_meters must be > 0");
  if (!(options.huber_meters > 0.0)) throw std::invalid_argument("GridLikelihoodOptions.huber_meters must be > 0");
  if (options.point_stride < 1) throw std::invalid_argument("GridLikelihoodOptions.point_stride must be >= 1");
}

void GridLikelihoodTerm::SetScan(const Points& points_robot) {
  points_.clear();
  for (std::size_t i = 0; i < points_robot.size(); i += options_.point_stride) points_.push_back(points_robot[i]);
}

double GridLikelihoodTerm::ComputeLogLikelihood(const Pose2& map_from_robot) const {
  return grid_->ScanLogLikelihood(points_, map_from_robot, options_.sigma_meters, options_.huber_meters);
}

}  // namespace raslam::gpf
