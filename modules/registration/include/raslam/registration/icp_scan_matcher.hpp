#pragma once

#include <cstddef>
#include <memory>
#include <string>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <Eigen/Core>

#include "raslam/core/points.hpp"
#include "raslam/core/pose2.hpp"

namespace raslam::registration {

struct IcpOptions {
  /// Correspondences farther apart than this are ignored by the fine alignment.
  double max_correspondence_distance_meters = 0.3;
  /// When > 0, a first alignment with this wider gate runs before the fine one, so that a poor
  /// initial guess (no odometry) still converges. 0 disables it.
  double coarse_correspondence_distance_meters = 1.0;
  int max_iterations = 30;
  /// ICP stops when the squared change of the transform falls below this (PCL's criterion).
  double transformation_epsilon = 1e-8;
  /// A source cloud with fewer points is not matched ("too few points").
  std::size_t min_points = 20;
  /// Acceptance: the fraction of source points with a target neighbour within
  /// `inlier_distance_meters` after alignment.
  double inlier_distance_meters = 0.15;
  double min_inlier_fraction = 0.35;
  /// Acceptance: mean squared point-to-point distance of the inliers.
  double max_fitness_square_meters = 0.01;
  /// After PCL's point-to-point ICP, this many Gauss-Newton steps on the point-to-line cost
  /// (Censi 2008's PL-ICP metric), re-associating each step. Point-to-point alone is biased on
  /// sparse 1-degree scans: points slide along walls. 0 disables the refinement.
  int point_to_line_iterations = 10;
  /// Residuals beyond this get Huber weights in the refinement (metres).
  double point_to_line_huber_meters = 0.05;
  /// Where the scan leaves a direction unconstrained at the solution (the ratio of its
  /// translation stddevs, weak over strong, above this; 0 = off), the initial guess stands along
  /// it (MatchResult::guess_kept_along): in a bare corridor every scan's beams hit the walls at
  /// the same distances ahead, and point-to-point ICP pulls the scan onto the target's beam
  /// pattern, whatever the guess. The ratio is the point-to-line information's; a scan with
  /// more than a fifth of its inliers at corners or trunks (no line through the target's
  /// neighbours: the point-to-line information misses them, and in a park they are half the
  /// scan) is never unconstrained. Off by default: BENCHMARKS.md, issue 15 fifth part.
  double weak_axis_keeps_guess_anisotropy = 0.0;
  /// The local line (normal) of a target point is fitted to the target points within this
  /// radius, at most `normal_max_neighbors` of them. A radius rather than a neighbour count keeps
  /// normals steady where the submap is dense (several scans of one wall).
  double normal_radius_meters = 0.25;
  int normal_max_neighbors = 30;
  /// The Hessian covariance σ² H⁻¹ is multiplied by this. The Hessian method is known to be
  /// overconfident (Censi 2007: it ignores the error of the correspondences themselves).
  double covariance_scale = 10.0;
  /// Floor of the per-axis standard deviation of the result, so the covariance is never
  /// singular: metres for x, y and radians for theta.
  double min_translation_stddev_meters = 0.002;
  double min_rotation_stddev_radians = 0.001;
};

/// Outcome of one match. A failed match is an outcome, not an error: `accepted` is false and
/// `failure` says why, and `target_from_source` holds the initial guess.
struct MatchResult {
  bool converged = false;
  bool accepted = false;
  std::string failure;
  int iterations = 0;
  std::size_t correspondences = 0;  ///< inliers used for fitness and covariance
  double inlier_fraction = 0.0;
  double fitness_square_meters = 0.0;  ///< mean squared distance of the inliers
  Pose2 target_from_source;
  /// Covariance of target_from_source in (x, y, theta): σ² H⁻¹ of the point-to-line cost at the
  /// solution, σ² the residual variance (Bengtsson & Baerveldt 2003), floored by the options.
  /// A corridor yields a long ellipse along its axis.
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity();
  /// With IcpOptions::weak_axis_keeps_guess_anisotropy: the unit direction (target frame) along
  /// which the scan constrained nothing and the guess stood; zero otherwise.
  Eigen::Vector2d guess_kept_along = Eigen::Vector2d::Zero();
};

/// What IcpScanMatcher::Discriminate finds.
struct Discrimination {
  double fraction = 0.0;  ///< of the line inliers at the match
  /// Twice the 80th percentile of their distances from their coordinate-wise median.
  double extent_meters = 0.0;
};

/// Planar ICP on pcl::IterativeClosestPoint restricted to SE(2) with
/// pcl::registration::TransformationEstimation2D, refined by point-to-line Gauss-Newton steps. Follows PCL's shape: set
/// a target once (its kd-tree is built once and kept), then align any number of sources against it.
class IcpScanMatcher {
 public:
  using PointT = pcl::PointXYZ;
  using Cloud = pcl::PointCloud<PointT>;
  using Ptr = std::shared_ptr<IcpScanMatcher>;

  /// Throws std::invalid_argument naming the offending option.
  explicit IcpScanMatcher(const IcpOptions& options = {});
  ~IcpScanMatcher();
  IcpScanMatcher(const IcpScanMatcher&) = delete;
  IcpScanMatcher& operator=(const IcpScanMatcher&) = delete;

  /// The cloud to match against (z ignored, points at z = 0). Builds its kd-tree.
  void setInputTarget(const Cloud::ConstPtr& target);
  /// Aligns `source` to the target starting from `initial_guess` (target_from_source).
  MatchResult Match(const Cloud::ConstPtr& source, const Pose2& initial_guess);
  /// As Match, with the fine alignment alone (no coarse stage): for a guess trusted to within
  /// `max_correspondence_distance_meters`, where the coarse gate could carry the scan onto a
  /// repeated structure beside the true pose.
  MatchResult MatchNear(const Cloud::ConstPtr& source, const Pose2& initial_guess);
  /// The points of `source` that lie on a target line at `match` (within the inlier distance)
  /// and whose point-to-line distance is larger by more than `margin_meters` at `alternative`:
  /// the points that tell the two poses apart. When a match and the odometry disagree, a few
  /// points in one place say something there carried the match away (a person walking ahead
  /// in a corridor); most of the scan, or points all over it, say the odometry is wrong.
  Discrimination Discriminate(const Cloud& source, const Pose2& match, const Pose2& alternative, double margin_meters);

  const IcpOptions& options() const { return options_; }

 private:
  class Impl;
  const IcpOptions options_;
  std::unique_ptr<Impl> impl_;
};

/// Every `stride`-th point of `points` (from the first), moved by `target_from_points`, appended
/// to `cloud` at z = 0; the cloud's width, height and is_dense are set for its new size.
void AppendToCloud(const Points2f& points, const Pose2& target_from_points, std::size_t stride,
                   IcpScanMatcher::Cloud* cloud);

/// `points` as they are, as a new cloud at z = 0.
IcpScanMatcher::Cloud::Ptr ToCloud(const Points2f& points);

}  // namespace raslam::registration
