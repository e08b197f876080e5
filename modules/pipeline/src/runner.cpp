#include "raslam/pipeline/runner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

namespace raslam::pipeline {

Mode ParseMode(const std::string& name) {
  if (name == "icp") return Mode::kIcp;
  if (name == "icp+grid") return Mode::kIcpGrid;
  if (name == "raslam") return Mode::kRaslam;
  if (name == "raslam+lc") return Mode::kRaslamLc;
  if (name == "localize") return Mode::kLocalize;
  throw std::invalid_argument("unknown mode '" + name + "' (modes: icp, icp+grid, raslam, raslam+lc, localize)");
}

std::string ToString(Mode mode) {
  switch (mode) {
    case Mode::kIcp:
      return "icp";
    case Mode::kIcpGrid:
      return "icp+grid";
    case Mode::kRaslam:
      return "raslam";
    case Mode::kRaslamLc:
      return "raslam+lc";
    case Mode::kLocalize:
      return "localize";
  }
  return "unknown";
}

namespace {

/// The element at size / 2 of the sorted values (reorders them); 0 for none.
double UpperMedian(std::vector<double>& values) {
  if (values.empty()) return 0.0;
  const auto middle = values.begin() + values.size() / 2;
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

/// Mode localize: registration and the particle filter on the saved grid, which no stage changes.
ModePipeline MakeLocalizePipeline(const RunOptions& options, const PriorMap* map) {
  if (map == nullptr || !map->grid)
    throw std::invalid_argument("mode localize needs a saved map with an occupancy grid");
  auto submap = std::make_shared<registration::LocalSubmap>(options.submap);
  ScanMatchOptions scan_match = options.scan_match;
  scan_match.match_with_odometry = options.localize.match_scans_with_odometry;
  ModePipeline mode;
  mode.pipeline.Add(std::make_unique<PreprocessStage>(options.preprocess))
      .Add(std::make_unique<OdometryStage>(options.odometry_noise, options.odometry_gate))
      .Add(std::make_unique<ScanMatchStage>(scan_match, submap))
      .Add(std::make_unique<GpfStage>(map->grid, nullptr, options.localization))
      .Add(std::make_unique<RelocalizationStage>(map->grid, submap, options.relocalization,
                                                 options.start_map_from_robot))
      .Add(std::make_unique<SubmapUpdateStage>(submap));
  mode.grid = map->grid;
  return mode;
}

}  // namespace

ModePipeline MakePipeline(const RunOptions& options, const PriorMap* map) {
  if (options.mode == Mode::kLocalize) return MakeLocalizePipeline(options, map);
  const bool resume = map != nullptr;
  if (resume && (!map->grid || !options.grid_enabled))
    throw std::invalid_argument("going on mapping in a saved map needs its occupancy grid");
  if (resume && options.mode == Mode::kRaslamLc)
    throw std::invalid_argument("mode raslam+lc cannot go on in a saved map: the saved run keeps no keyframe "
                                "scans to rebuild the map from after a loop closure (use mode raslam)");
  auto submap = std::make_shared<registration::LocalSubmap>(options.submap);
  std::shared_ptr<grid::OccupancyGrid> grid;
  if (resume) {
    grid = map->grid;
  } else if (options.grid_enabled) {
    grid = std::make_shared<grid::OccupancyGrid>(options.grid);
  }
  std::shared_ptr<ramf::FeatureMap> features;
  if (UsesFilter(options.mode))
    features = resume && map->features ? map->features : std::make_shared<ramf::FeatureMap>(options.feature_map);
  std::shared_ptr<loop_closure::LoopCloser> closer;
  if (options.mode == Mode::kRaslamLc) closer = std::make_shared<loop_closure::LoopCloser>(options.loop_closure);
  ModePipeline mode;
  Pipeline& pipeline = mode.pipeline;
  pipeline.Add(std::make_unique<PreprocessStage>(options.preprocess));
  if (features) pipeline.Add(std::make_unique<FeatureExtractionStage>(options.features));
  ScanMatchOptions scan_match = options.scan_match;
  scan_match.map_corrects_the_pose = options.mode != Mode::kIcp;
  pipeline.Add(std::make_unique<OdometryStage>(options.odometry_noise, options.odometry_gate))
      .Add(std::make_unique<ScanMatchStage>(scan_match, submap));
  if (grid) pipeline.Add(std::make_unique<MovingObjectFilterStage>(grid, options.moving_objects));
  if (options.mode == Mode::kIcpGrid && grid)
    pipeline.Add(std::make_unique<GridRefineStage>(grid, options.grid_refine));
  if (UsesFilter(options.mode))
    pipeline.Add(std::make_unique<GpfStage>(grid, features, options.localization));
  if (resume)
    pipeline.Add(std::make_unique<RelocalizationStage>(grid, submap, options.relocalization,
                                                       options.start_map_from_robot));
  if (grid) pipeline.Add(std::make_unique<GridUpdateStage>(grid));
  if (features) pipeline.Add(std::make_unique<FeatureMapUpdateStage>(features));
  pipeline.Add(std::make_unique<SubmapUpdateStage>(submap));
  if (closer) pipeline.Add(std::make_unique<LoopClosureStage>(closer, grid, features, submap));
  mode.grid = grid;
  mode.features = features;
  mode.loop_closer = closer;
  return mode;
}

void ValidateRunOptions(const RunOptions& options) {
  RunOptions all = options;
  all.mode = Mode::kRaslamLc;  // the mode with the most components
  all.grid_enabled = true;
  MakePipeline(all);
  const grid::LikelihoodFieldMatcher grid_refine(options.grid_refine);
  auto grid = std::make_shared<grid::OccupancyGrid>(options.grid);
  const RelocalizationStage relocalization(grid, std::make_shared<registration::LocalSubmap>(options.submap),
                                           options.relocalization, std::nullopt);
}

RunSummary Run(FrameSource& source, const RunOptions& options, const Progress& progress, const PriorMap* map) {
  ModePipeline mode = MakePipeline(options, map);
  Pipeline& pipeline = mode.pipeline;
  RunSummary summary;
  const auto start = std::chrono::steady_clock::now();
  Frame frame;
  std::optional<PoseGaussian> previous_pose;
  double previous_time = 0.0, first_time = 0.0;
  std::vector<double> effective_sample_sizes;
  std::vector<double> map_agreements;
  bool previous_belief_reset = false;
  std::optional<Pose2> previous_belief_moved;
  MapLocalization previous_localization = MapLocalization::kOff;
  LocalizationSummary& localization = summary.localization;
  while (source.Next(frame)) {
    frame.previous_map_from_robot = previous_pose;
    frame.previous_time_seconds = previous_time;
    frame.previous_belief_reset = previous_belief_reset;
    frame.previous_belief_moved = previous_belief_moved;
    pipeline.Process(frame);
    previous_belief_reset = frame.belief_reset;
    previous_belief_moved = frame.belief_moved;

    switch (frame.localization) {
      case MapLocalization::kOff:
        break;
      case MapLocalization::kLost:
        ++localization.frames_lost;
        if (previous_localization == MapLocalization::kTracking || previous_localization == MapLocalization::kFound)
          localization.events.push_back({LocalizationEvent::Kind::kLost, frame.index, frame.time_seconds});
        break;
      case MapLocalization::kFound:
        localization.events.push_back({LocalizationEvent::Kind::kFound, frame.index, frame.time_seconds});
        [[fallthrough]];
      case MapLocalization::kTracking:
        ++localization.frames_tracking;
        if (std::isfinite(frame.map_agreement)) map_agreements.push_back(frame.map_agreement);
        break;
    }
    previous_localization = frame.localization;

    if (summary.frames == 0) {
      first_time = frame.time_seconds;
    } else {
      const double interval = frame.time_seconds - previous_time;
      summary.faults.longest_interval_seconds = std::max(summary.faults.longest_interval_seconds, interval);
      if (interval > options.scan_match.gap_seconds) ++summary.faults.time_gaps;
    }
    ++summary.frames;
    if (frame.odom_from_robot) ++summary.frames_with_odometry;
    if (!frame.scan.ranges_meters.empty() && frame.points_robot.empty()) ++summary.faults.scans_without_returns;
    if (frame.odometry_fault == OdometryFault::kNonFinite) ++summary.faults.non_finite_odometry;
    if (frame.odometry_fault == OdometryFault::kJump) ++summary.faults.odometry_jumps;
    if (frame.motion_source == MotionSource::kPrediction) ++summary.failed_matches;
    if (frame.match.degenerate) ++summary.degenerate_matches;
    if (frame.match.moving_with_the_robot) ++summary.matches_moving_with_the_robot;
    summary.moving_object_points += frame.dropped_beams.size();
    if (frame.correction.attempted) {
      ++summary.corrections_attempted;
      if (!frame.correction.map_matched) ++summary.corrections_without_map_match;
      if (frame.correction.effective_sample_size > 0.0)
        effective_sample_sizes.push_back(frame.correction.effective_sample_size);
      if (frame.correction.low_effective_sample_size) ++summary.low_effective_sample_size_updates;
    }
    summary.log_duration_seconds = frame.time_seconds - first_time;
    summary.laser_trajectory.push_back({frame.timestamp, frame.time_seconds, frame.map_from_laser()});
    summary.robot_path.push_back(frame.map_from_robot.mean);
    previous_pose = frame.map_from_robot;
    previous_time = frame.time_seconds;
    summary.wall_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (progress) progress(frame, summary);
  }
  summary.median_effective_sample_size = UpperMedian(effective_sample_sizes);
  localization.median_map_agreement = UpperMedian(map_agreements);
  for (const auto& stage : pipeline.stages())
    if (const auto* relocalization = dynamic_cast<const RelocalizationStage*>(stage.get()))
      localization.searches = relocalization->localizer().searches();
  if (mode.loop_closer) {
    // Every pose follows the optimized graph: the laser keeps its mounting on the robot.
    const std::vector<Pose2> corrected = mode.loop_closer->CorrectedPath();
    for (std::size_t i = 0; i < corrected.size() && i < summary.robot_path.size(); ++i) {
      const Pose2 robot_from_laser = Between(summary.robot_path[i], summary.laser_trajectory[i].pose);
      summary.robot_path[i] = corrected[i];
      summary.laser_trajectory[i].pose = corrected[i] * robot_from_laser;
    }
  }
  summary.timings = pipeline.Timings();
  summary.grid = mode.grid;
  summary.features = mode.features;
  summary.loop_closer = mode.loop_closer;
  return summary;
}

}  // namespace raslam::pipeline
