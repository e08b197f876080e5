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

namespace internal {
class MapRebuild;
}

/// DESIGN step 6, the whole correction: hands each frame at its final pose to the LoopCloser and,
/// after an optimization, moves everything the mapping keeps in the map frame onto the optimized
/// graph: the frame's own belief and the local submap (by the current keyframe's correction),
/// each landmark (by the correction of the keyframe it was last seen from; then the RAMF fusion)
/// and the occupancy grid (rebuilt from the keyframes' scans at their corrected poses, when some
/// keyframe moved enough: LoopClosureEvent::rebuild_maps). The path of every frame follows the
/// graph through CorrectTrajectory.
///
/// With LoopCloserOptions::rebuild_scans_per_frame > 0 the grid is rebuilt over the frames that
/// follow (see there): until it is done, the maps and the belief stay where they were (the front
/// end's frame) and the closer gets each pose moved onto the graph by graph_from_front(). Not
/// thread-safe; frames in order.
class MapCorrector {
 public:
  /// `grid` and `features` may be null (a run without them); `closer` and `submap` may not
  /// (std::invalid_argument).
  MapCorrector(std::shared_ptr<LoopCloser> closer, std::shared_ptr<grid::OccupancyGrid> grid,
               std::shared_ptr<ramf::FeatureMap> features, std::shared_ptr<registration::LocalSubmap> submap);
  ~MapCorrector();

  /// One frame at its final pose, after the maps took it in. When the maps move onto the graph,
  /// the frame's map_from_robot is moved (its covariance rotates with it) and frame.belief_moved
  /// says by how much.
  LoopClosureEvent Update(Frame& frame);

  /// Ends a rebuild still under way and moves the maps onto the graph (after the last frame,
  /// before the maps are read); a grid that a later optimization left behind is rebuilt at once.
  void Finish();

  /// Puts every pose of a run onto the optimized graph: `robot_path[i]` (map_from_robot of frame
  /// i) becomes the graph's pose of frame i, and `laser_trajectory[i]` moves with it, keeping
  /// the laser's mounting on the robot. Frames the closer has not seen stay as they are.
  void CorrectTrajectory(std::vector<Pose2>* robot_path, Trajectory* laser_trajectory) const;

  const LoopCloser& closer() const { return *closer_; }
  /// The graph's frame from the frame the maps and the belief are in (identity but while a
  /// rebuild is under way).
  const Pose2& graph_from_front() const { return graph_from_front_; }
  /// Wall time spent moving the landmarks and rebuilding the grid after optimizations (on this
  /// thread: a rebuild on the worker thread counts only the waiting for it).
  double map_rebuild_seconds() const { return map_rebuild_seconds_; }
  /// Times the grid was rebuilt from the keyframes.
  std::size_t map_rebuilds() const { return map_rebuilds_; }

 private:
  /// A landmark seen in this frame now follows this frame's keyframe.
  void AnchorLandmarks(const Frame& frame);
  /// The keyframes' poses on the graph now.
  std::vector<Pose2> GraphPoses() const;
  /// Every keyframe's scan that has points, with its laser's pose on the graph.
  std::vector<grid::OccupancyGrid::PlacedScan> KeyframeScans() const;
  /// The grid rebuilt from every keyframe's scan at its pose on the graph, in place.
  void RebuildNow();
  /// Queues every keyframe's scan at its pose on the graph for a new grid.
  void StartRebuild();
  /// Hands the rebuild the scans the grid took since it started (its journal).
  void QueueJournal();
  /// QueueJournal, then lets the rebuild insert its share.
  void FeedRebuild();
  /// Swaps the rebuilt grid in and moves the belief, the submap and the landmarks onto the
  /// graph as the rebuild saw it. `frame` may be null (Finish).
  void FinishRebuild(Frame* frame);
  /// Moves the belief, the submap and the landmarks by `front_correction` (the front end's frame
  /// to the graph's near the current pose), the landmarks by their keyframes' own corrections
  /// to `keyframe_poses` (the graph's poses of the first keyframes; later ones follow
  /// front_correction). `frame` may be null.
  void MoveFront(const Pose2& front_correction, const std::vector<Pose2>& keyframe_poses, Frame* frame);

  struct LandmarkAnchor {
    std::size_t times_seen = 0;
    std::size_t keyframe = 0;
  };
  std::shared_ptr<LoopCloser> closer_;
  std::shared_ptr<grid::OccupancyGrid> grid_;
  std::shared_ptr<ramf::FeatureMap> features_;
  std::shared_ptr<registration::LocalSubmap> submap_;
  std::map<long, LandmarkAnchor> landmark_anchors_;  ///< by landmark id
  Pose2 graph_from_front_;
  bool front_moved_ = false;        ///< graph_from_front_ is not the identity
  std::vector<Pose2> front_poses_;  ///< per keyframe, where the maps placed it
  bool rebuild_wanted_ = false;     ///< some keyframe moved enough since the grid was built
  std::unique_ptr<internal::MapRebuild> rebuild_;
  std::size_t rebuild_frames_left_ = 0;
  Pose2 rebuild_graph_from_front_;  ///< graph_from_front_ when the rebuild started
  Pose2 since_rebuild_;             ///< the corrections of the optimizations since then
  bool since_rebuild_moved_ = false;
  std::vector<Pose2> rebuild_poses_;  ///< the keyframes' graph poses the rebuild used
  double map_rebuild_seconds_ = 0.0;
  std::size_t map_rebuilds_ = 0;
};

}  // namespace raslam::loop_closure
