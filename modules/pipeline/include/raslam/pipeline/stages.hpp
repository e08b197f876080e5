#pragma once

#include <deque>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <utility>

#include "raslam/core/stage.hpp"
#include "raslam/features/tree_extractor.hpp"
#include "raslam/gpf/localizer.hpp"
#include "raslam/grid/likelihood_field_matcher.hpp"
#include "raslam/grid/occupancy_grid.hpp"
#include "raslam/loop_closure/map_corrector.hpp"
#include "raslam/ramf/feature_map.hpp"
#include "raslam/registration/icp_scan_matcher.hpp"
#include "raslam/registration/local_submap.hpp"
#include "raslam/registration/motion.hpp"
#include "raslam/registration/motion_estimator.hpp"
#include "raslam/relocalization/map_tracker.hpp"

namespace raslam::pipeline {

struct PreprocessOptions {
  double min_range_meters = 0.1;   ///< closer returns (the robot itself, dust) are dropped
  double max_range_meters = 40.0;  ///< farther returns are dropped (also every no-return reading)
};

/// DESIGN step 1: valid returns of the scan as points in the robot frame (mounting applied).
class PreprocessStage : public Stage {
 public:
  explicit PreprocessStage(const PreprocessOptions& options);

 protected:
  void ProcessFrame(Frame& frame) override;

 private:
  const PreprocessOptions options_;
};

using registration::OdometryGateOptions;
using registration::ScanMatchOptions;

/// DESIGN step 2: the frame's relative motion u_k, from its odometry and its scan
/// (registration::MotionEstimator::Estimate).
class MotionStage : public Stage {
 public:
  MotionStage(const ScanMatchOptions& options, const registration::OdometryNoiseOptions& odometry_noise,
              const OdometryGateOptions& odometry_gate, std::shared_ptr<const registration::LocalSubmap> submap);

 protected:
  void CheckInputs(const Frame& frame) const override;
  void ProcessFrame(Frame& frame) override;

 private:
  registration::MotionEstimator estimator_;
};

/// Offers the scan to the local submap at the frame's final pose. Runs last.
class SubmapUpdateStage : public Stage {
 public:
  explicit SubmapUpdateStage(std::shared_ptr<registration::LocalSubmap> submap);

 protected:
  void ProcessFrame(Frame& frame) override;

 private:
  std::shared_ptr<registration::LocalSubmap> submap_;
};

struct FeatureExtractionOptions {
  /// Extract tree trunks from raw scans (the runs with a feature map). Inputs that bring their
  /// own detections (Victoria Park) are used as they come either way. Indoors it finds pillars,
  /// door frames and furniture legs (what the features do to the error: BENCHMARKS.md).
  bool enabled = true;
  features::TreeExtractorOptions extractor;
};

/// DESIGN step 5's front end: the trunks of the frame's raw scan, moved into the robot frame
/// (laser mounting applied to the centres and their covariances), into frame.features. A frame
/// without raw ranges keeps the features its source gave it.
class FeatureExtractionStage : public Stage {
 public:
  explicit FeatureExtractionStage(const FeatureExtractionOptions& options);

 protected:
  void ProcessFrame(Frame& frame) override;

 private:
  const FeatureExtractionOptions options_;
  features::TreeExtractor extractor_;
};

struct MovingObjectFilterOptions {
  bool enabled = false;
  /// A point is on a moving object when its cell and every cell within `margin_cells` of it
  /// has an occupancy probability at or below this: space the map has seen free many times
  /// (from the 0.5 of an unknown cell, each miss of the default grid multiplies the odds by
  /// 2/3; four more misses than hits reach 0.165). In (0, 0.5).
  double max_free_probability = 0.2;
  /// Cells around the point's cell that must be free as well, so that a point on a wall with a
  /// small pose error is never dropped (cells).
  int margin_cells = 2;
  /// The filter acts only after this many scans are in the map (the first ones see nothing free).
  std::size_t min_scans_in_map = 10;
};

/// DESIGN step 1's optional part, after registration (it needs the pose): drops the points that
/// fall in space the map has seen free many times (people walking through) from the frame's
/// points, and marks their beams so that the grid update skips them.
class MovingObjectFilterStage : public Stage {
 public:
  MovingObjectFilterStage(std::shared_ptr<const grid::OccupancyGrid> grid, const MovingObjectFilterOptions& options);

 protected:
  void ProcessFrame(Frame& frame) override;

 private:
  std::shared_ptr<const grid::OccupancyGrid> grid_;
  const MovingObjectFilterOptions options_;
  double max_log_odds_;
};

/// Mode icp+grid (DESIGN step 4 as a correction): refines the registered pose against the
/// occupancy grid's likelihood field; an unaccepted refinement leaves the pose as it was.
class GridRefineStage : public Stage {
 public:
  GridRefineStage(std::shared_ptr<const grid::OccupancyGrid> grid, const grid::LikelihoodFieldMatcherOptions& options);

 protected:
  void ProcessFrame(Frame& frame) override;

 private:
  std::shared_ptr<const grid::OccupancyGrid> grid_;
  grid::LikelihoodFieldMatcher matcher_;
};

using gpf::LocalizationOptions;
using gpf::ProposalSearchOptions;

/// Modes raslam, raslam+lc and localize (DESIGN step 3): the Gaussian particle filter's
/// correction of the frame against the grid and the feature map (gpf::Localizer::Correct).
class GpfStage : public Stage {
 public:
  explicit GpfStage(std::shared_ptr<gpf::Localizer> localizer);

 protected:
  void ProcessFrame(Frame& frame) override;

 private:
  std::shared_ptr<gpf::Localizer> localizer_;
};

using relocalization::RelocalizationOptions;

/// Mode localize, after the particle filter: keeps the belief on a saved map, lost and found
/// again (relocalization::MapTracker::Track).
class RelocalizationStage : public Stage {
 public:
  explicit RelocalizationStage(std::shared_ptr<relocalization::MapTracker> tracker);

 protected:
  void ProcessFrame(Frame& frame) override;

 private:
  std::shared_ptr<relocalization::MapTracker> tracker_;
};

/// DESIGN step 5: updates the feature map (RAMF) with the frame's features at its final pose.
class FeatureMapUpdateStage : public Stage {
 public:
  explicit FeatureMapUpdateStage(std::shared_ptr<ramf::FeatureMap> features);

 protected:
  void ProcessFrame(Frame& frame) override;

 private:
  std::shared_ptr<ramf::FeatureMap> features_;
};

/// DESIGN step 4: inserts the scan into the occupancy grid at the frame's final pose.
class GridUpdateStage : public Stage {
 public:
  explicit GridUpdateStage(std::shared_ptr<grid::OccupancyGrid> grid);

 protected:
  void ProcessFrame(Frame& frame) override;

 private:
  std::shared_ptr<grid::OccupancyGrid> grid_;
};

/// DESIGN step 6: the frame at its final pose to the loop closure, which corrects the maps and
/// the frame's belief after an optimization (loop_closure::MapCorrector::Update).
class LoopClosureStage : public Stage {
 public:
  explicit LoopClosureStage(std::shared_ptr<loop_closure::MapCorrector> corrector);

 protected:
  void ProcessFrame(Frame& frame) override;

 private:
  std::shared_ptr<loop_closure::MapCorrector> corrector_;
};

}  // namespace raslam::pipeline
