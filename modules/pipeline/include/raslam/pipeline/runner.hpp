#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "raslam/core/stage.hpp"
#include "raslam/core/trajectory.hpp"
#include "raslam/pipeline/stages.hpp"

namespace raslam::pipeline {

/// The tool's modes (DESIGN: the paper's conditions). `icp`: registration only; `icp+grid`:
/// registration, then a correction against the occupancy grid; `raslam`: registration, the
/// Gaussian particle filter on the grid and feature likelihoods, grid and feature map updates.
/// `raslam+lc`: raslam with loop closure (keyframe pose graph, Lu-Milios alignment). Every mode
/// builds the grid unless RunOptions::grid_enabled is false. `localize`: registration and the
/// particle filter on a saved map (PriorMap) that does not change, with relocalization.
enum class Mode { kIcp, kIcpGrid, kRaslam, kRaslamLc, kLocalize };

/// Modes raslam and raslam+lc: the particle filter and the feature map.
inline bool UsesFilter(Mode mode) { return mode == Mode::kRaslam || mode == Mode::kRaslamLc; }

/// "icp", "icp+grid", "raslam", "raslam+lc", "localize"; throws std::invalid_argument naming the unknown mode.
Mode ParseMode(const std::string& name);
std::string ToString(Mode mode);

/// Mode localize.
struct LocalizeOptions {
  /// Match each scan against the local submap (ICP) for the motion even when odometry gives it.
  /// Off by default: on a saved map the particle filter matches every scan against the whole
  /// map, and ICP is the slowest stage. Frames without odometry are always matched. Turn it on
  /// for odometry that stalls and jumps (MIT-CSAIL's repeats a pose for 4-6 scans). README.md,
  /// "Saved maps, localization and a second session", gives what each setting measured.
  bool match_scans_with_odometry = false;
};

/// Everything a run is configured by. Every default lives in the component option structs.
struct RunOptions {
  Mode mode = Mode::kRaslam;
  /// False for inputs without raw scans (Victoria Park: odometry and tree detections only):
  /// no occupancy grid is built, matched against or written.
  bool grid_enabled = true;
  PreprocessOptions preprocess;
  registration::OdometryNoiseOptions odometry_noise;
  OdometryGateOptions odometry_gate;
  ScanMatchOptions scan_match;
  MovingObjectFilterOptions moving_objects;
  registration::LocalSubmapOptions submap;
  grid::OccupancyGridOptions grid;
  grid::LikelihoodFieldMatcherOptions grid_refine;  ///< mode icp+grid
  LocalizationOptions localization;                 ///< mode raslam
  FeatureExtractionOptions features;                ///< mode raslam
  ramf::FeatureMapOptions feature_map;              ///< mode raslam
  loop_closure::LoopCloserOptions loop_closure;     ///< mode raslam+lc
  LocalizeOptions localize;                         ///< mode localize
  RelocalizationOptions relocalization;             ///< mode localize, and a run going on in a saved map
  /// Mode localize: the first frame's map_from_robot, or none to find it in the whole map.
  /// Not part of the YAML configuration (the command line's --start).
  std::optional<Pose2> start_map_from_robot;
};

/// A map made by an earlier run: to localize against (mode localize, which leaves it as it is)
/// or to go on mapping in (multi-session mapping: modes icp, icp+grid and raslam). Either way the
/// run starts from RunOptions::start_map_from_robot, or, without one, relocalizes in the map
/// first; a resumed run adds nothing to the map while its pose in it is not known.
struct PriorMap {
  std::shared_ptr<grid::OccupancyGrid> grid;
  /// Mode raslam: the saved landmarks to go on with (map_io::ReadLandmarksCsv); null starts an
  /// empty feature map.
  std::shared_ptr<ramf::FeatureMap> features;
};

/// Where a program's own stage runs among a mode's stages (Plugins):
/// - kAfterPreprocessing: the scan's points are in frame.points_robot, nothing is estimated yet
///   (drop points, add features);
/// - kAfterLocalization: frame.map_from_robot is the frame's final pose, and no map has the
///   frame yet (what the maps take from the frame can still change);
/// - kAfterMapping: every map has the frame, loop closure included (read the results).
enum class StagePoint { kAfterPreprocessing, kAfterLocalization, kAfterMapping };

/// What a program adds to the stages of a mode (MakePipeline, Slam, Run). The program may keep
/// a plain pointer to a stage or a term it hands over, valid while the pipeline lives, to give
/// it what it needs before each frame (a GPS fix for a term, a region for a stage).
struct Plugins {
  /// Stages, each run at its point; several at one point run in the order given.
  std::vector<std::pair<StagePoint, std::unique_ptr<Stage>>> stages;
  /// Measurement models the particle filter weighs after the grid and the features (modes
  /// raslam, raslam+lc and localize): log p(z | map_from_robot) of, e.g., a position fix.
  std::vector<std::shared_ptr<const gpf::LikelihoodTerm>> likelihood_terms;
};

/// A mode's stages and the map they build.
struct ModePipeline {
  Pipeline pipeline;
  std::shared_ptr<const grid::OccupancyGrid> grid;              ///< null when grid_enabled is false
  std::shared_ptr<const ramf::FeatureMap> features;             ///< mode raslam; null otherwise
  std::shared_ptr<const loop_closure::LoopCloser> loop_closer;  ///< mode raslam+lc; null otherwise
  /// Mode raslam+lc: puts the path on the optimized graph; null otherwise.
  std::shared_ptr<loop_closure::MapCorrector> map_corrector;  ///< Slam::Summary finishes its rebuild
  /// Mode localize, and a run that goes on in a saved map: the belief on that map; null otherwise.
  std::shared_ptr<relocalization::MapTracker> tracker;
};

/// The stages of `options.mode`, in order; with a prior map, the ones that continue it; with
/// `plugins`, its stages at their points and its terms in the particle filter (moved out of
/// it). Throws std::invalid_argument on invalid options, for mode localize without a prior map
/// with a grid, for mode raslam+lc with one (the saved run keeps no keyframe scans to rebuild
/// the map from after a loop closure), and for likelihood terms in a mode without the filter.
ModePipeline MakePipeline(const RunOptions& options, const PriorMap* map = nullptr, Plugins* plugins = nullptr);

/// Builds every component `options` configure, whichever the mode uses, so that a value out of
/// range is found before a run starts: throws std::invalid_argument naming the option's field.
void ValidateRunOptions(const RunOptions& options);

/// What went wrong in the input, as the pipeline met it. None of it stops a run.
struct InputFaults {
  /// Intervals between consecutive scans longer than scan_match.gap_seconds (scans missing),
  /// and the longest interval of the run.
  std::size_t time_gaps = 0;
  double longest_interval_seconds = 0.0;
  std::size_t scans_without_returns = 0;  ///< scans with beams but not one usable: no match, no map update
  std::size_t non_finite_odometry = 0;    ///< NaN or infinite readings, ignored
  std::size_t odometry_jumps = 0;         ///< increments the odometry gate rejected

  std::size_t total() const { return time_gaps + scans_without_returns + non_finite_odometry + odometry_jumps; }
};

/// Mode localize: how the belief fared against the saved map.
struct LocalizationEvent {
  enum class Kind { kLost, kFound };
  Kind kind = Kind::kLost;
  std::size_t frame_index = 0;
  double time_seconds = 0.0;
};
struct LocalizationSummary {
  std::size_t frames_tracking = 0;  ///< frames whose belief followed the map (found ones included)
  std::size_t frames_lost = 0;      ///< frames without a pose in the map (before the first fix too)
  std::size_t searches = 0;         ///< global searches of the map
  /// Every loss of a tracked belief and every relocalization, in order.
  std::vector<LocalizationEvent> events;
  double median_map_agreement = 0.0;  ///< over the tracked frames
};

/// The wall time of each frame through the pipeline, whole and per stage (seconds).
struct FrameTimes {
  std::vector<std::string> stage_names;
  std::vector<float> seconds;        ///< per frame
  std::vector<float> stage_seconds;  ///< per frame, one per stage in stage_names' order
};

/// What a robot waiting for each pose sees: how long one frame takes.
struct Latency {
  double median_seconds = 0.0;
  double p99_seconds = 0.0;  ///< the 99th percentile (nearest rank)
  double max_seconds = 0.0;
  std::size_t max_frame = 0;  ///< the frame that took max_seconds
  /// Mean time of a frame in the first and in the last tenth of the run (all frames when fewer
  /// than 10), and last over first (0 when the first is 0).
  double first_tenth_mean_seconds = 0.0;
  double last_tenth_mean_seconds = 0.0;
  double growth() const {
    return first_tenth_mean_seconds > 0.0 ? last_tenth_mean_seconds / first_tenth_mean_seconds : 0.0;
  }
};
Latency LatencyOf(const FrameTimes& times);

/// Where loop closure's time went (mode raslam+lc), seconds over the run.
struct LoopClosureTimes {
  double candidate_search_seconds = 0.0;
  double verification_seconds = 0.0;     ///< the ICP of the candidates
  double optimization_seconds = 0.0;     ///< the graph, with its consistency checks
  double map_rebuild_seconds = 0.0;      ///< the grid rebuilt from the keyframes, the landmarks moved
  double path_correction_seconds = 0.0;  ///< every frame's pose put on the graph, at the end
  std::size_t map_rebuilds = 0;
};

struct RunSummary {
  std::size_t frames = 0;
  std::size_t failed_matches = 0;      ///< frames where the prediction stood in for the match
  std::size_t degenerate_matches = 0;  ///< accepted matches marked degenerate (a bare corridor)
  /// Matches not taken because they followed something moving with the robot (with odometry).
  std::size_t matches_moving_with_the_robot = 0;
  std::size_t frames_with_odometry = 0;  ///< with a finite odometry reading
  InputFaults faults;
  /// Map corrections (icp+grid, raslam): frames where one was attempted, and of those the ones
  /// where the scan did not match the map (the registered pose stood, or fed the filter as is).
  std::size_t corrections_attempted = 0;
  /// Scan points the moving-object filter dropped, over the whole run.
  std::size_t moving_object_points = 0;
  std::size_t corrections_without_map_match = 0;
  /// raslam: median effective sample size of the filter's updates, and updates below the
  /// filter's threshold.
  double median_effective_sample_size = 0.0;
  std::size_t low_effective_sample_size_updates = 0;
  double log_duration_seconds = 0.0;  ///< last minus first timestamp
  double wall_seconds = 0.0;
  /// Seconds of log per second of wall time; 0 before any wall time has passed.
  double real_time_factor() const { return wall_seconds > 0.0 ? log_duration_seconds / wall_seconds : 0.0; }
  Trajectory laser_trajectory;                       ///< map_from_laser of every frame, stamped as the input
  std::vector<Pose2> robot_path;                     ///< map_from_robot of every frame, for the map picture
  std::shared_ptr<const grid::OccupancyGrid> grid;   ///< the occupancy map at the end, or null
  std::shared_ptr<const ramf::FeatureMap> features;  ///< the landmark map (mode raslam), or null
  /// Mode raslam+lc: the keyframes and the pose graph (laser_trajectory and robot_path already
  /// follow it), or null.
  std::shared_ptr<const loop_closure::LoopCloser> loop_closer;
  std::vector<StageTiming> timings;
  FrameTimes frame_times;
  LoopClosureTimes loop_closure_times;
  LocalizationSummary localization;  ///< mode localize
};

/// Called after every frame with the frame just finished and the summary so far.
using Progress = std::function<void(const Frame&, const RunSummary&)>;

/// Runs the pipeline of `options.mode` over every frame of `source`. Throws what the source
/// throws (InputError) and std::invalid_argument for invalid options.
RunSummary Run(FrameSource& source, const RunOptions& options, const Progress& progress = {},
               const PriorMap* map = nullptr, Plugins* plugins = nullptr);

}  // namespace raslam::pipeline
