#pragma once

#include <chrono>
#include <cstddef>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "raslam/core/frame.hpp"
#include "raslam/core/pose2.hpp"
#include "raslam/core/trajectory.hpp"
#include "raslam/pipeline/runner.hpp"

namespace raslam::pipeline {

/// The library's push interface: a robot program hands it each scan as it arrives and gets the
/// robot's pose back at once; odometry comes as its own stream. It runs the stages of
/// `options.mode` (MakePipeline) on every scan; loop closure corrects the graph inside it, and
/// Summary() and RobotPath() give every pose as the optimized graph places it. pipeline::Run and
/// the command-line tool are a loop over a FrameSource that calls AddFrame.
///
/// Thread-safety: none. Call every method from one thread, or serialize the calls; the maps it
/// returns are updated by the next Add call.
class Slam {
 public:
  /// A new map, with a program's own stages and likelihood terms (Plugins). Throws
  /// std::invalid_argument as MakePipeline does.
  explicit Slam(const RunOptions& options, Plugins plugins = {});
  /// Going on mapping in a saved map (modes icp, icp+grid, raslam), or localizing against it
  /// (mode localize); `map`'s grid is the one the run changes. Throws std::invalid_argument as
  /// MakePipeline does.
  Slam(const RunOptions& options, const PriorMap& map, Plugins plugins = {});
  /// The same on the map saved in `saved_map_directory` (ReadSavedMap; the landmarks too when
  /// going on mapping in mode raslam). Throws InputError naming a missing or malformed file.
  Slam(const RunOptions& options, const std::string& saved_map_directory, Plugins plugins = {});
  ~Slam();
  Slam(const Slam&) = delete;
  Slam& operator=(const Slam&) = delete;

  /// The laser's mounting on the robot (robot_from_laser), for AddScan; identity by default.
  void SetLaserMounting(const Pose2& robot_from_laser) { robot_from_laser_ = robot_from_laser; }

  /// One wheel-odometry reading (odom_from_robot) of the stream AddScan takes its odometry
  /// from; stamps in increasing order (a reading not after the newest is ignored). The reading
  /// at a scan's stamp is interpolated between the readings around it (position linearly, the
  /// heading along the shorter turn); a stamp up to kMaxOdometryLeadSeconds after the newest
  /// reading extends the last two readings' motion; before the first reading, or further ahead,
  /// the scan has no odometry.
  void AddOdometry(double time_seconds, const Pose2& odom_from_robot);
  static constexpr double kMaxOdometryLeadSeconds = 0.5;

  /// One laser scan taken at `time_seconds` (stamps in increasing order), with the mounting of
  /// SetLaserMounting and the odometry of AddOdometry: returns the robot's pose
  /// (map_from_robot) and its covariance after the scan.
  PoseGaussian AddScan(const LaserScan& scan, double time_seconds);

  /// Landmark detections (tree trunks, poles; in the robot frame) at `time_seconds`, without a
  /// scan (Victoria Park's detector output), with the odometry of AddOdometry: returns the pose.
  /// The options must have the grid off (RunOptions::grid_enabled) and a mode with the filter.
  PoseGaussian AddLandmarks(const std::vector<FeatureObservation>& features, double time_seconds);

  /// A frame as a FrameSource recorded it (index, stamp, scan, mounting, odometry, features):
  /// the stages fill in its estimate. Frames in order; `frame.index` is set to their count.
  void AddFrame(Frame& frame);

  /// Frames so far.
  std::size_t frames() const { return summary_.frames; }
  /// The latest frame's pose (map_from_robot); none before the first frame.
  const std::optional<PoseGaussian>& Pose() const { return previous_pose_; }
  /// map_from_robot of every frame, as the optimized pose graph places it (mode raslam+lc) or as
  /// each frame's estimate left it.
  std::vector<Pose2> RobotPath() const;
  /// The occupancy map (null with the grid off), the landmark map (modes raslam, raslam+lc;
  /// else null) and the pose graph (mode raslam+lc; else null), as they are now.
  std::shared_ptr<const grid::OccupancyGrid> Map() const { return mode_.grid; }
  std::shared_ptr<const ramf::FeatureMap> Landmarks() const { return mode_.features; }
  std::shared_ptr<const loop_closure::LoopCloser> Graph() const { return mode_.loop_closer; }

  /// The counters and the per-frame trajectory so far, each pose as its frame left it (no loop
  /// correction): what a progress report needs every frame, without a copy.
  const RunSummary& SummarySoFar() const { return summary_; }
  /// The whole run so far: every pose as the optimized graph places it, the medians, the stage
  /// timings and the maps.
  RunSummary Summary() const;

  /// Writes the run's folder as `raslam run` does, without its report.json (StageRunOutputs):
  /// every file lands at once, or, on an error (OutputError naming the file), none does.
  void Save(const std::string& directory) const;

 private:
  Slam(const RunOptions& options, const PriorMap* map, Plugins plugins);
  /// The odometry reading at `time_seconds` from the AddOdometry stream, if it has one.
  std::optional<Pose2> OdometryAt(double time_seconds) const;
  /// A frame for AddScan and AddLandmarks: the next index, the stamp, the mounting, the odometry.
  Frame NewFrame(double time_seconds) const;
  /// Appends the frame just processed to summary_.frame_times (`seconds` through the pipeline).
  void RecordTimes(double seconds);

  const RunOptions options_;
  ModePipeline mode_;
  RunSummary summary_;
  std::chrono::steady_clock::time_point start_;
  Pose2 robot_from_laser_;
  std::deque<std::pair<double, Pose2>> odometry_;  ///< (stamp, odom_from_robot), oldest first
  // Carried from frame to frame.
  std::optional<PoseGaussian> previous_pose_;
  double previous_time_ = 0.0, first_time_ = 0.0;
  bool previous_belief_reset_ = false;
  std::optional<Pose2> previous_belief_moved_;
  MapLocalization previous_localization_ = MapLocalization::kOff;
  std::vector<double> effective_sample_sizes_;
  std::vector<double> map_agreements_;
};

}  // namespace raslam::pipeline
