#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/StdVector>

#include "raslam/gpf/likelihood_term.hpp"
#include "raslam/grid/occupancy_grid.hpp"

namespace raslam::gpf {

struct GridLikelihoodOptions {
  /// Standard deviation of an endpoint's distance to the nearest obstacle (metres).
  double sigma_meters = 0.1;
  /// Distances beyond this count linearly, not quadratically (Huber): an endpoint on a person or
  /// on a wall the map has not seen yet pulls with bounded force (metres).
  double huber_meters = 0.05;
  /// Every n-th point of the scan enters the likelihood (fewer points: a faster filter and a
  /// weaker map term that may not hold the pose in long corridors; BENCHMARKS.md).
  std::size_t point_stride = 1;
};

/// The endpoint (likelihood-field) model over the occupancy slice: log p(z | x) =
/// −Σ ρ(d(x ⊕ pᵢ)) / σ² over the selected endpoints, ρ Huber (Thrun, Burgard & Fox, Probabilistic Robotics,
/// likelihood field model). SetScan before each update; the grid must outlive the term.
class GridLikelihoodTerm : public LikelihoodTerm {
 public:
  using Points = std::vector<Eigen::Vector2f, Eigen::aligned_allocator<Eigen::Vector2f>>;

  /// Throws std::invalid_argument naming the offending option.
  GridLikelihoodTerm(std::shared_ptr<const grid::OccupancyGrid> grid, const GridLikelihoodOptions& options = {});

  /// The endpoints of the current frame, robot frame.
  void SetScan(const Points& points_robot);
  std::size_t point_count() const { return points_.size(); }
  /// The selected endpoints (every point_stride-th of SetScan's), robot frame.
  const Points& points() const { return points_; }

  std::string name() const override { return "grid"; }

 protected:
  double ComputeLogLikelihood(const Pose2& map_from_robot) const override;

 private:
  std::shared_ptr<const grid::OccupancyGrid> grid_;
  const GridLikelihoodOptions options_;
  Points points_;
};

}  // namespace raslam::gpf
