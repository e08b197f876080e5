#include "raslam/pipeline/slam.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "raslam/io/staged_outputs.hpp"
#include "raslam/pipeline/outputs.hpp"

namespace raslam::pipeline {
namespace {

/// The element at size / 2 of the sorted values (reorders them); 0 for none.
double UpperMedian(std::vector<double> values) {
  if (values.empty()) return 0.0;
  const auto middle = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

/// The pose a fraction f of the way from a to b: position linearly, heading along the shorter turn.
Pose2 Interpolate(const Pose2& a, const Pose2& b, double f) {
  const Eigen::Vector2d t = (1.0 - f) * a.translation() + f * b.translation();
  return Pose2(t.x(), t.y(), a.theta() + f * NormalizeAngle(b.theta() - a.theta()));
}

}  // namespace

Slam::Slam(const RunOptions& options, Plugins plugins) : Slam(options, nullptr, std::move(plugins)) {}

Slam::Slam(const RunOptions& options, const PriorMap& map, Plugins plugins) : Slam(options, &map, std::move(plugins)) {}

Slam::Slam(const RunOptions& options, const std::string& saved_map_directory, Plugins plugins)
    : Slam(options, ReadSavedMap(saved_map_directory, options, UsesFilter(options.mode)), std::move(plugins)) {}

Slam::Slam(const RunOptions& options, const PriorMap* map, Plugins plugins)
    : options_(options), mode_(MakePipeline(options, map, &plugins)), start_(std::chrono::steady_clock::now()) {}

Slam::~Slam() = default;

void Slam::AddOdometry(double time_seconds, const Pose2& odom_from_robot) {
  if (!odometry_.empty() && !(time_seconds > odometry_.back().first)) return;
  odometry_.emplace_back(time_seconds, odom_from_robot);
  // Keep what the next scans can still ask for: the readings from the one at or before the
  // latest frame's stamp on.
  while (odometry_.size() > 2 && summary_.frames > 0 && odometry_[1].first <= previous_time_) odometry_.pop_front();
}

std::optional<Pose2> Slam::OdometryAt(double time_seconds) const {
  if (odometry_.empty() || time_seconds < odometry_.front().first) return std::nullopt;
  const auto after = std::upper_bound(odometry_.begin(), odometry_.end(), time_seconds,
                                      [](double t, const std::pair<double, Pose2>& r) { return t < r.first; });
  if (after == odometry_.end()) {
    const auto& [last_time, last] = odometry_.back();
    if (time_seconds - last_time > kMaxOdometryLeadSeconds) return std::nullopt;
    if (time_seconds == last_time || odometry_.size() < 2) return last;
    const auto& [before_time, before] = odometry_[odometry_.size() - 2];
    // The last two readings' motion, extended: last · (before⁻¹ last)^f.
    const double f = (time_seconds - last_time) / (last_time - before_time);
    return last * Pose2::FromVector(f * Between(before, last).vector());
  }
  const auto& [b_time, b] = *after;
  const auto& [a_time, a] = *(after - 1);
  return Interpolate(a, b, (time_seconds - a_time) / (b_time - a_time));
}

Frame Slam::NewFrame(double time_seconds) const {
  Frame frame;
  char stamp[32];
  std::snprintf(stamp, sizeof stamp, "%.6f", time_seconds);
  frame.timestamp = stamp;
  frame.time_seconds = time_seconds;
  frame.robot_from_laser = robot_from_laser_;
  frame.odom_from_robot = OdometryAt(time_seconds);
  return frame;
}

PoseGaussian Slam::AddScan(const LaserScan& scan, double time_seconds) {
  Frame frame = NewFrame(time_seconds);
  frame.scan = scan;
  AddFrame(frame);
  return frame.map_from_robot;
}

PoseGaussian Slam::AddLandmarks(const std::vector<FeatureObservation>& features, double time_seconds) {
  if (mode_.grid)
    throw std::invalid_argument("Slam::AddLandmarks: a run without scans needs the grid off (grid_enabled)");
  if (!mode_.features)
    throw std::invalid_argument("Slam::AddLandmarks: mode " + ToString(options_.mode) + " keeps no landmarks");
  Frame frame = NewFrame(time_seconds);
  frame.features = features;
  AddFrame(frame);
  return frame.map_from_robot;
}

void Slam::AddFrame(Frame& frame) {
  RunSummary& summary = summary_;
  frame.index = summary.frames;
  frame.previous_map_from_robot = previous_pose_;
  frame.previous_time_seconds = previous_time_;
  frame.previous_belief_reset = previous_belief_reset_;
  frame.previous_belief_moved = previous_belief_moved_;
  const auto start = std::chrono::steady_clock::now();
  mode_.pipeline.Process(frame);
  RecordTimes(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  previous_belief_reset_ = frame.belief_reset;
  previous_belief_moved_ = frame.belief_moved;

  LocalizationSummary& localization = summary.localization;
  switch (frame.localization) {
    case MapLocalization::kOff:
      break;
    case MapLocalization::kLost:
      ++localization.frames_lost;
      if (previous_localization_ == MapLocalization::kTracking || previous_localization_ == MapLocalization::kFound)
        localization.events.push_back({LocalizationEvent::Kind::kLost, frame.index, frame.time_seconds});
      break;
    case MapLocalization::kFound:
      localization.events.push_back({LocalizationEvent::Kind::kFound, frame.index, frame.time_seconds});
      [[fallthrough]];
    case MapLocalization::kTracking:
      ++localization.frames_tracking;
      if (std::isfinite(frame.map_agreement)) map_agreements_.push_back(frame.map_agreement);
      break;
  }
  previous_localization_ = frame.localization;

  if (summary.frames == 0) {
    first_time_ = frame.time_seconds;
  } else {
    const double interval = frame.time_seconds - previous_time_;
    summary.faults.longest_interval_seconds = std::max(summary.faults.longest_interval_seconds, interval);
    if (interval > options_.scan_match.gap_seconds) ++summary.faults.time_gaps;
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
      effective_sample_sizes_.push_back(frame.correction.effective_sample_size);
    if (frame.correction.low_effective_sample_size) ++summary.low_effective_sample_size_updates;
  }
  summary.log_duration_seconds = frame.time_seconds - first_time_;
  summary.laser_trajectory.push_back({frame.timestamp, frame.time_seconds, frame.map_from_laser()});
  summary.robot_path.push_back(frame.map_from_robot.mean);
  previous_pose_ = frame.map_from_robot;
  previous_time_ = frame.time_seconds;
  summary.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void Slam::RecordTimes(double seconds) {
  FrameTimes& times = summary_.frame_times;
  const auto& stages = mode_.pipeline.stages();
  if (times.stage_names.empty())
    for (const auto& stage : stages) times.stage_names.push_back(stage->name());
  times.seconds.push_back(static_cast<float>(seconds));
  for (const auto& stage : stages) times.stage_seconds.push_back(static_cast<float>(stage->timing().last_seconds));
}

std::vector<Pose2> Slam::RobotPath() const {
  std::vector<Pose2> path = summary_.robot_path;
  if (mode_.map_corrector) mode_.map_corrector->CorrectTrajectory(&path, nullptr);
  return path;
}

RunSummary Slam::Summary() const {
  // A grid rebuild still under way ends here, so that the maps read below follow the graph.
  if (mode_.map_corrector) mode_.map_corrector->Finish();
  RunSummary summary = summary_;
  summary.median_effective_sample_size = UpperMedian(effective_sample_sizes_);
  summary.localization.median_map_agreement = UpperMedian(map_agreements_);
  if (mode_.tracker) summary.localization.searches = mode_.tracker->localizer().searches();
  // Every pose follows the optimized graph: the laser keeps its mounting on the robot.
  if (mode_.map_corrector) {
    const auto start = std::chrono::steady_clock::now();
    mode_.map_corrector->CorrectTrajectory(&summary.robot_path, &summary.laser_trajectory);
    LoopClosureTimes& lc = summary.loop_closure_times;
    lc.path_correction_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const loop_closure::LoopCloser& closer = mode_.map_corrector->closer();
    lc.candidate_search_seconds = closer.candidate_search_seconds();
    lc.verification_seconds = closer.verification_seconds();
    lc.optimization_seconds = closer.optimization_seconds();
    lc.map_rebuild_seconds = mode_.map_corrector->map_rebuild_seconds();
    lc.map_rebuilds = mode_.map_corrector->map_rebuilds();
  }
  summary.timings = mode_.pipeline.Timings();
  summary.grid = mode_.grid;
  summary.features = mode_.features;
  summary.loop_closer = mode_.loop_closer;
  return summary;
}

void Slam::Save(const std::string& directory) const {
  io::StagedOutputs outputs(directory);
  StageRunOutputs(outputs, Summary(), options_);
  outputs.Commit();
}

}  // namespace raslam::pipeline
