#pragma once

#include <memory>
#include <optional>

#include "raslam/core/frame.hpp"
#include "raslam/core/pose2.hpp"
#include "raslam/grid/likelihood_field_matcher.hpp"
#include "raslam/grid/occupancy_grid.hpp"
#include "raslam/registration/local_submap.hpp"
#include "raslam/relocalization/global_localizer.hpp"

namespace raslam::relocalization {

struct RelocalizationOptions {
  /// A tracked belief is lost when the scan's agreement with the map at it (MapAgreement, at
  /// global.inlier_distance_meters) stays below this ...
  double lost_agreement = 0.3;
  /// ... for this long (seconds of the input's time).
  double lost_after_seconds = 2.0;
  /// The uncertainty of a start pose given by the caller (metres, radians).
  double start_stddev_meters = 0.2;
  double start_stddev_radians = 0.1;
  GlobalLocalizerOptions global;
};

/// Keeps a belief on a saved map that does not change. The first frame starts from the caller's
/// start pose (refined against the map), or, without one, the pose is lost. While tracking, a
/// scan that stays out of agreement with the map (lost_agreement, lost_after_seconds) loses the
/// pose. While lost, the frame's belief is dead reckoning and the GlobalLocalizer searches the
/// map; when it accepts a pose, the belief is replaced by it (frame.belief_reset) and the local
/// submap moved along. Not thread-safe; frames in order.
class MapTracker {
 public:
  /// `start`: the first frame's map_from_robot, or none to search the whole map. Throws
  /// std::invalid_argument naming an offending option, or for a null grid or submap.
  MapTracker(std::shared_ptr<const grid::OccupancyGrid> grid, std::shared_ptr<registration::LocalSubmap> submap,
             const RelocalizationOptions& options, std::optional<Pose2> start);

  /// One frame after the map correction: writes frame.localization, frame.map_agreement and
  /// frame.belief_reset, and frame.map_from_robot when the pose was found (or started).
  void Track(Frame& frame);

  const GlobalLocalizer& localizer() const { return localizer_; }

 private:
  /// The first frame: from the start pose, refined, when there is one.
  void Start(Frame& frame);
  /// While tracking: the agreement at the frame's pose, and whether the pose is now lost.
  double CheckAgreement(const Frame& frame);
  /// Replaces the frame's belief with `found` and moves the submap the same way.
  void Reset(Frame& frame, const PoseGaussian& found);

  std::shared_ptr<const grid::OccupancyGrid> grid_;
  std::shared_ptr<registration::LocalSubmap> submap_;
  const RelocalizationOptions options_;
  const std::optional<Pose2> start_;
  GlobalLocalizer localizer_;
  grid::LikelihoodFieldMatcher start_refiner_;
  bool tracking_ = false;
  std::optional<double> disagreeing_since_seconds_;
};

}  // namespace raslam::relocalization
