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
  /// Standard deviation of an endpoint's distance to the nearest obstacle: weighs the map
  /// against the prior pose when one is given (metres).
  double sigma_meters = 0.05;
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
  /// Gauss-Newton Hessian of the cost at the result (1/m², 1/(m·rad), 1/rad²): the information
  /// of the refined pose in (x, y, θ) map coordinates, the prior's included. Set when accepted.
  Eigen::Matrix3d information = Eigen::Matrix3d::Zero();
};

/// Scan-to-map matching against the grid's likelihood field: Gauss-Newton on
/// Σ ρ(d(T pᵢ) / σ) + (T − μ)ᵀ P⁻¹ (T − μ), d = OccupancyGrid::EndpointDistanceMeters, ρ Huber,
/// N(μ, P) an optional prior on the pose (the registered pose and its covariance). With the prior
/// the result is the maximum a posteriori pose: a corridor's map constrains only the across
/// direction and the prior holds the along direction. DESIGN step 4: the map corrects the pose
/// that registration proposes.
class LikelihoodFieldMatcher {
 public:
  using Points = std::vector<Eigen::Vector2f, Eigen::aligned_allocator<Eigen::Vector2f>>;

  /// Throws std::invalid_argument naming the offending option.
  explicit LikelihoodFieldMatcher(const LikelihoodFieldMatcherOptions& options = {});

  /// Starts at `initial_map_from_robot`; `prior`, when not null, adds its Gaussian term (its
  /// covariance must be positive definite).
  LikelihoodFieldMatch Match(const OccupancyGrid& grid, const Points& points_robot, const Pose2& initial_map_from_robot,
                             const PoseGaussian* prior = nullptr) const;

 private:
  const LikelihoodFieldMatcherOptions options_;
};

}  // namespace raslam::grid
