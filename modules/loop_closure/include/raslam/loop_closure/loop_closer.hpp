#pragma once

#include <cstddef>
#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <Eigen/StdVector>

#include "raslam/core/frame.hpp"
#include "raslam/core/pose2.hpp"
#include "raslam/loop_closure/pose_graph.hpp"
#include "raslam/registration/icp_scan_matcher.hpp"

namespace raslam::loop_closure {

struct LoopCloserOptions {
  /// A frame becomes a keyframe (a vertex of the pose graph) when the robot has moved this far
  /// or turned this much since the last keyframe.
  double keyframe_distance_meters = 0.5;
  double keyframe_rotation_radians = 0.5;
  /// Candidates: keyframes within this distance of the new keyframe's estimate, plus 3 σ of the
  /// drift the path since then may have gathered (drift_per_meter × path length).
  double search_radius_meters = 3.0;
  double drift_per_meter = 0.02;
  double max_search_radius_meters = 10.0;
  /// A candidate lies at least this much driven path behind the new keyframe: nearer ones are
  /// the sequential chain, which the scan matcher already ties.
  double min_path_separation_meters = 8.0;
  /// The candidate's submap: its keyframe and this many keyframes on either side.
  std::size_t submap_half_keyframes = 4;
  /// At most this many candidates (the nearest) are verified per keyframe.
  std::size_t max_candidates = 2;
  /// The loop search runs at every this many keyframes (1: at each). Consecutive keyframes of
  /// a revisit see the same place; verifying every one of them mostly repeats the same loop.
  std::size_t search_every_keyframes = 2;
  /// Verification: ICP of the keyframe's scan against the candidate's submap, from the
  /// estimated relative pose, from headings this far to either side of it and from positions
  /// this far ahead, behind and to either side. Every start the ICP accepts must end within the
  /// agreement tolerance of the best one: along a featureless corridor the starts end in
  /// different places, and the match is ambiguous, so it is rejected.
  double heading_offsets_radians = 0.15;
  double position_offsets_meters = 0.4;
  /// When those agree, starts this far ahead, behind and to either side too (0 = off). A start
  /// the ICP accepts at half this distance or more from the best match shows that the scan fits
  /// two places: along a corridor whose rooms repeat every 2 m, drift put the guess one room
  /// off, and every near start ended on the wrong room with a tight covariance (measured:
  /// BENCHMARKS.md, issue 15 sixth part).
  double wide_position_offsets_meters = 1.0;
  double agreement_meters = 0.05;
  double agreement_radians = 0.01;
  registration::IcpOptions icp = StrictIcp();
  /// Verification matches at most this many points of each scan (every k-th point): a 361-beam
  /// scan costs twice a 180-beam one and tells ICP little more about a loop.
  std::size_t max_points_per_scan = 180;
  /// Loop edge information: the inverse of the ICP covariance times this (< 1 weakens it).
  double loop_information_scale = 1.0;
  /// A loop match whose translation is this many times less certain along its weakest direction
  /// than along its strongest (ratio of standard deviations) is a corridor seen twice: it fixes
  /// the lateral position and the heading, but its information along the axis comes from the
  /// noise of the wall normals and from where the two clouds end, not from structure. Along that
  /// axis the edge gets a standard deviation of max_search_radius_meters (0 = off).
  double max_match_anisotropy = 10.0;
  /// A loop match whose beams, placed by the match, pass through walls the candidate's submap
  /// saw (SeenWalls) on more than this fraction of them is rejected (0 = off, the default). It
  /// catches matches slid along a corridor onto the wrong doorway, but true matches outdoors
  /// reach 0.1-0.15 (beams that graze trunks): off by default (BENCHMARKS.md, issue 15).
  double max_through_wall_fraction = 0.0;
  /// Consistency: new loop edges that raise the graph's χ² at the optimum by more than this each
  /// are taken back, and after an optimization a loop edge whose own χ² exceeds it disagrees with
  /// the rest of the graph and is removed (3 dof; 16.27 is the 99.9 % point).
  double max_loop_chi_square = 16.27;
  OptimizerOptions optimizer = RobustOptimizer();
  /// Maps built from the keyframes (the occupancy grid) are worth rebuilding only when some
  /// keyframe moved more than this since the last rebuild: LoopClosureEvent::rebuild_maps.
  double rebuild_shift_meters = 0.05;
  double rebuild_shift_radians = 0.01;
  /// How the grid is rebuilt (MapCorrector). 0: from every keyframe at once, in the frame of the
  /// loop closure. N > 0: N keyframe scans per frame, after which the scans the frames since
  /// added follow; the maps and the pose move onto the graph when the rebuild is done, after
  /// ceil(keyframes / N) frames, and until then the front end goes on in the maps as they were.
  /// The result does not depend on the wall clock, nor on rebuild_on_worker_thread.
  std::size_t rebuild_scans_per_frame = 0;
  /// With rebuild_scans_per_frame > 0: the rebuild runs on a second thread, and the frame the
  /// rebuild is due in waits for it only if it is not done yet.
  bool rebuild_on_worker_thread = false;

  static registration::IcpOptions StrictIcp();
  static OptimizerOptions RobustOptimizer();
};

/// What one Update did.
struct LoopClosureEvent {
  bool keyframe_added = false;
  std::size_t proposed = 0;  ///< candidates verified
  std::size_t accepted = 0;  ///< loop edges kept after the consistency check
  std::size_t rejected = 0;  ///< failed verification or the consistency check
  bool optimized = false;
  /// map_from_robot(after) = correction · map_from_robot(before) for the current frame.
  Pose2 correction;
  /// When optimized: per keyframe, its pose after times the inverse of its pose before.
  std::vector<Pose2> keyframe_corrections;
  /// Some keyframe moved by more than rebuild_shift_* since the last event that said so (or
  /// since it was added): rebuild what was built from the keyframes' scans.
  bool rebuild_maps = false;
};

struct Keyframe {
  std::size_t frame_index = 0;
  Pose2 map_from_robot;  ///< as optimized
  LaserScan scan;        ///< for rebuilding the grid
  Pose2 robot_from_laser;
  std::vector<Eigen::Vector2f, Eigen::aligned_allocator<Eigen::Vector2f>> points_robot;
  Pose2 map_from_robot_at_rebuild;  ///< where the maps last placed this keyframe's scan
  /// This keyframe in the frame of the one before, as the front end measured it (the sequential
  /// edge's measurement); identity for the first.
  Pose2 previous_from_this;
  double path_meters = 0.0;  ///< driven path from the start to this keyframe
};

/// DESIGN step 6 (Lu & Milios 1997): keyframes are the vertices of a pose graph; sequential
/// edges carry the filter's relative motion between keyframes with the registration's
/// uncertainty, loop edges come from matching a new keyframe against old keyframes near it. The
/// graph is optimized (robust kernel, first pose fixed) whenever a loop edge is added, loop
/// edges that then disagree with the rest are dropped, and every frame's pose is kept relative
/// to its keyframe, so the whole path follows the graph.
class LoopCloser {
 public:
  using Keyframes = std::vector<Keyframe, Eigen::aligned_allocator<Keyframe>>;

  /// Throws std::invalid_argument naming the offending option.
  explicit LoopCloser(const LoopCloserOptions& options = {});
  ~LoopCloser();
  LoopCloser(const LoopCloser&) = delete;
  LoopCloser& operator=(const LoopCloser&) = delete;

  /// One frame at its final pose (frames in order, from index 0). May add a keyframe, search
  /// loops from it and optimize; the event's correction moves the current pose (and what the
  /// caller keeps in the map frame near it) to the optimized graph.
  LoopClosureEvent Update(const Frame& frame);
  /// The same with the frame at `map_from_robot` in the graph's frame instead of its own
  /// map_from_robot mean (a caller whose maps follow the graph with a delay, MapCorrector).
  LoopClosureEvent Update(const Frame& frame, const Pose2& map_from_robot);

  /// A loop edge from elsewhere (a place recogniser, a test): keyframe `to` in the frame of
  /// keyframe `from`. It is optimized and checked like the closer's own; returns whether it was
  /// kept. Throws std::out_of_range for a keyframe that does not exist.
  bool AddLoopEdge(std::size_t from, std::size_t to, const Pose2& measurement, const Eigen::Matrix3d& information);

  /// Every frame's map_from_robot as the graph now places it. A frame between keyframes k and
  /// k + 1 is placed relative to both (k's pose · its pose relative to k, and k + 1's pose · its
  /// pose relative to k + 1 through the sequential measurement) and interpolated by its position
  /// between them, so the optimization's correction changes smoothly along the path instead of
  /// jumping at every keyframe.
  std::vector<Pose2> CorrectedPath() const;
  const Keyframes& keyframes() const { return keyframes_; }
  /// The keyframe a frame's pose is kept relative to.
  std::size_t KeyframeOf(std::size_t frame_index) const { return anchors_[frame_index].keyframe; }
  const PoseGraph& graph() const { return graph_; }
  /// Indices into graph().edges of the loop edges kept.
  const std::vector<std::size_t>& loop_edges() const { return loop_edges_; }
  std::size_t proposed() const { return proposed_; }
  std::size_t rejected() const { return rejected_; }
  /// Why candidates were rejected: no start of the ICP was accepted; the accepted starts
  /// disagreed; the match sent its beams through seen walls (rejected_through_walls); the edge
  /// failed the consistency check (when added, or later).
  std::size_t rejected_no_match() const { return rejected_no_match_; }
  std::size_t rejected_ambiguous() const { return rejected_ambiguous_; }
  /// Loop matches whose axis was left free (max_match_anisotropy), kept or not.
  std::size_t degenerate_loops() const { return degenerate_loops_; }
  /// Matches rejected by max_through_wall_fraction.
  std::size_t rejected_through_walls() const { return rejected_through_walls_; }
  std::size_t rejected_inconsistent() const { return rejected_inconsistent_; }
  std::size_t optimizations() const { return optimizations_; }
  /// Wall time spent finding candidates, verifying them (ICP) and optimizing the graph (with its
  /// checks).
  double candidate_search_seconds() const { return candidate_search_seconds_; }
  double verification_seconds() const { return verification_seconds_; }
  double optimization_seconds() const { return optimization_seconds_; }
  const LoopCloserOptions& options() const { return options_; }

 private:
  struct Anchor {
    std::size_t keyframe = 0;
    Pose2 keyframe_from_robot;
  };
  /// Appends the keyframe of `frame` (at `pose`, with the driven path so far).
  void AddKeyframe(const Frame& frame, const Pose2& pose, LoopClosureEvent* event);
  /// The covariance of the motion since the last keyframe, grown by the frame's increment
  /// (the frame at `pose`).
  void AccumulateCovariance(const Frame& frame, const Pose2& pose);
  /// The loop search from keyframe `current`: verifies its candidates and optimizes with the
  /// loop edges found; fills the event's counts, corrections and rebuild flag.
  void CloseLoops(std::size_t current, LoopClosureEvent* event);
  /// The nearest keyframes far enough behind `current` along the path, at most max_candidates,
  /// from different visits.
  std::vector<std::size_t> Candidates(std::size_t current) const;
  /// Whether some keyframe moved by more than rebuild_shift_* since the maps last placed it;
  /// then every keyframe's placement is taken as the new one.
  bool MovedSinceRebuild();
  /// Verifies candidate keyframe `c` for the newest keyframe; adds a loop edge when it matches.
  bool TryLoop(std::size_t candidate);
  /// The ICP match of `source` on the candidate's submap (set as the matcher's target) from
  /// `guess` and the offset starts, when every accepted start agrees and no wide start fits
  /// elsewhere; nullopt (counted) otherwise.
  std::optional<registration::MatchResult> VerifiedMatch(const registration::IcpScanMatcher::Cloud::ConstPtr& source,
                                                         const Pose2& guess);
  /// max_through_wall_fraction: the newest keyframe's beams, placed at `candidate_from_current`,
  /// pass through more of the walls the submap `members` saw than allowed.
  bool ThroughWalls(std::size_t candidate, const std::vector<std::size_t>& members,
                    const Pose2& candidate_from_current) const;
  /// Optimizes with the loop edges from `first_new_edge` on, just added to a graph whose χ² was
  /// `chi_square_before`. Takes the new edges back (and the poses) when they raise the χ² at the
  /// optimum by more than max_loop_chi_square each; otherwise drops any loop edge whose own χ²
  /// then exceeds it and optimizes again. Returns false when the new edges were taken back.
  bool OptimizeAndCheck(std::size_t first_new_edge, double chi_square_before);

  const LoopCloserOptions options_;
  Keyframes keyframes_;
  std::vector<Anchor> anchors_;  ///< one per frame
  PoseGraph graph_;
  std::vector<std::size_t> loop_edges_;
  Eigen::Matrix3d covariance_since_keyframe_ = Eigen::Matrix3d::Zero();
  double path_meters_ = 0.0;
  Pose2 last_pose_;
  std::size_t keyframes_since_search_ = 0;
  std::size_t proposed_ = 0, rejected_ = 0, optimizations_ = 0;
  std::size_t rejected_no_match_ = 0, rejected_ambiguous_ = 0, rejected_inconsistent_ = 0;
  std::size_t degenerate_loops_ = 0;
  std::size_t rejected_through_walls_ = 0;
  double candidate_search_seconds_ = 0.0, verification_seconds_ = 0.0, optimization_seconds_ = 0.0;
  std::unique_ptr<registration::IcpScanMatcher> matcher_;
};

}  // namespace raslam::loop_closure
