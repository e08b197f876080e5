#pragma once

#include <cstdint>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include <Eigen/Core>
#include <Eigen/StdVector>

#include "raslam/core/pose2.hpp"

namespace raslam::loop_closure {

/// Negative information for a loop match: where an old visit saw a wall, a new scan's beams
/// cannot pass. A match slid along a corridor onto the wrong opening (the old visit saw one edge
/// of a doorway, the new scan the other) fits its points to walls, but sends the beams that went
/// through the doorway through the old visit's wall beside it.
///
/// Cells of kCellMeters hold the old visit's points; a cell blocks a beam when points of at least
/// two of the old keyframes lie in it or next to it, so one scan's spurious short return blocks
/// nothing.
class SeenWalls {
 public:
  static constexpr double kCellMeters = 0.1;
  /// A beam counts when it crosses a blocking cell more than this before its own return.
  static constexpr double kBeforeReturnMeters = 0.3;
  using Points = std::vector<Eigen::Vector2f, Eigen::aligned_allocator<Eigen::Vector2f>>;

  /// One old keyframe's points, placed in the frame the walls are kept in.
  void AddKeyframe(const Points& points, const Pose2& walls_from_points);

  /// The fraction of the new scan's beams (every other point, beams longer than 0.6 m) that,
  /// with the scan's robot at walls_from_robot, cross a blocking cell where the new scan itself
  /// saw nothing. 0 for a scan with no such beam.
  double ThroughFraction(const Points& points_robot, const Pose2& walls_from_robot,
                         const Pose2& robot_from_laser) const;

 private:
  std::unordered_map<std::int64_t, int> keyframes_near_;  ///< cell → old keyframes with a point in or next to it
  std::unordered_set<std::int64_t> occupied_;             ///< cells with an old point
};

}  // namespace raslam::loop_closure
