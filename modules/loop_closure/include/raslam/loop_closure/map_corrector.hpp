#pragma once

#include <cstddef>
#include <map>
#include <memory>
#include <vector>

#include "raslam/core/frame.hpp"
#include "raslam/core/pose2.hpp"
#include "raslam/core/trajectory.hpp"
#include "raslam/grid/occupancy_grid.hpp"
#include "raslam/loop_closure/loop_closer.hpp"
#include "raslam/ramf/feature_map.hpp"
#include "raslam/registration/local_submap.hpp"

namespace raslam::loop_closure {

/// DESIGN step 6, the whole correction: hands each frame at its final pose to the LoopCloser and,
/// after an optimization, moves everything the mapping keeps in the map frame onto the optimized
/// graph: the frame's own belief and the local submap (by the current keyframe's correction),
/// each landmark (by the correction of the keyframe it was last seen from; then the RAMF fusion)
/// and the occupancy grid (rebuilt from the keyframes' scans at their corrected poses, when some
/// keyframe moved enough: LoopClosureEvent::rebuild_maps). The path of every frame follows the
/// graph through CorrectTrajectory. Not thread-safe; frames in order.
class MapCorrector {
 public:
  /// `grid` and `features` may be null (a run without them); `closer` and `submap` may not
  /// (std::invalid_argument).
  MapCorrector(std::shared_ptr<LoopCloser> closer, std::shared_ptr<grid::OccupancyGrid> grid,
               std::shared_ptr<ramf::FeatureMap> features, std::shared_ptr<registration::LocalSubmap> submap);

  /// One frame at its final pose, after the maps took it in. After an optimization the frame's
  /// map_from_robot is moved (its covariance rotates with it) and frame.belief_moved says by how much.
  LoopClosureEvent Update(Frame& frame);

  /// Puts every pose of a run onto the optimized graph: `robot_path[i]` (map_from_robot of frame
  /// i) becomes the graph's pose of frame i, and `laser_trajectory[i]` moves with it, keeping
  /// the laser's mounting on the robot. Frames the closer has not seen stay as they are.
  void CorrectTrajectory(std::vector<Pose2>* robot_path, Trajectory* laser_trajectory) const;

  const LoopCloser& closer() const { return *closer_; }
  /// Wall time spent moving the landmarks and rebuilding the grid after optimizations.
  double map_rebuild_seconds() const { return map_rebuild_seconds_; }
  /// Times the grid was rebuilt from the keyframes.
  std::size_t map_rebuilds() const { return map_rebuilds_; }

 private:
  /// A landmark seen in this frame now follows this frame's keyframe.
  void AnchorLandmarks(const Frame& frame);
  /// The landmarks follow their keyframes' corrections, and the grid is rebuilt.
  void MoveMaps(const LoopClosureEvent& event);

  struct LandmarkAnchor {
    std::size_t times_seen = 0;
    std::size_t keyframe = 0;
  };
  std::shared_ptr<LoopCloser> closer_;
  std::shared_ptr<grid::OccupancyGrid> grid_;
  std::shared_ptr<ramf::FeatureMap> features_;
  std::shared_ptr<registration::LocalSubmap> submap_;
  std::map<long, LandmarkAnchor> landmark_anchors_;  ///< by landmark id
  double map_rebuild_seconds_ = 0.0;
  std::size_t map_rebuilds_ = 0;
};

}  // namespace raslam::loop_closure
