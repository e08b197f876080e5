#pragma once

#include <Eigen/Core>
#include <Eigen/StdVector>
#include <cstddef>
#include <string>
#include <vector>

#include "raslam/core/pose2.hpp"
#include "raslam/grid/occupancy_grid.hpp"

namespace raslam::grid {

struct LikelihoodFieldMatcherOptions {
  int max_iterations = 10;
  /// Residuals (distances to the nearest obstacle) beyond this get Huber weights.
  double huber_meters = 0.05;
  /// Points whose distance is at the field's truncation carry no gradient; fewer than this many
  /// usable points and the refinement is not attempted.
  std::size_t min_points = 20;
  /// A refinement that moves the pose farther than this from the start is rejected (metres,
  /// radians).
  double max_correction_meters = 0.3;
  double max_correction_radians = 0.1;
};

struct LikelihoodFieldMatch {
  bool accepted = false;
  std::string failure;
  int iterations = 0;
  std::size_t points_used = 0;
  Pose2 map_from_robot;               ///< the refined pose, or the start when not accepted
  double mean_distance_meters = 0.0;  ///< mean distance of the used points at the result
};

/// Scan-to-map matching against the grid's likelihood field: Gauss-Newton on
/// Σ ρ(d(T pᵢ)), d the distance to the nearest occupied cell (bilinear between cell centres),
/// ρ Huber. DESIGN step 4: the map corrects the pose that registration proposes.
class LikelihoodFieldMatcher {
 public:
  using Points = std::vector<Eigen::Vector2f, Eigen::aligned_allocator<Eigen::Vector2f>>;

  /// Throws std::invalid_argument naming the offending option.
  explicit LikelihoodFieldMatcher(const LikelihoodFieldMatcherOptions& options = {});

  LikelihoodFieldMatch Match(const OccupancyGrid& grid, const Points& points_robot,
                             const Pose2& initial_map_from_robot) const;

 private:
  const LikelihoodFieldMatcherOptions options_;
};

}  // namespace raslam::grid
