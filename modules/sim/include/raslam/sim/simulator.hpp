#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "raslam/core/frame.hpp"
#include "raslam/core/trajectory.hpp"
#include "raslam/sim/world.hpp"

namespace raslam::sim {

struct LaserModelOptions {
  int beam_count = 180;
  double angle_min_radians = -M_PI / 2.0;
  double angle_increment_radians = M_PI / 180.0;
  double max_range_meters = 30.0;        ///< beyond this the laser sees nothing
  double no_return_range_meters = 50.0;  ///< value written for a beam that saw nothing
  double range_noise_stddev_meters = 0.01;
  /// A beam randomly reports an invalid reading (range 0, as lasers report a failed
  /// measurement): it carries no information. A dropout written as a no-return would tell the
  /// map that the beam passed through the wall it failed to see.
  double dropout_probability = 0.02;
  /// Range noise that grows with the range: the stddev is range_noise_stddev_meters +
  /// range_noise_fraction_of_range x range (lasers quote e.g. 1 cm + 0.5 %).
  double range_noise_fraction_of_range = 0.0;
  /// A beam randomly returns short of the surface it looks at (dust, rain, a reflection off
  /// glass): a range drawn uniformly between 0.05 m and the true range.
  double short_return_probability = 0.0;
};

/// Systematic odometry errors: the odometry reports (1 + translation_scale_error) times the distance
/// driven and (1 + rotation_scale_error) times the angle turned (wheel diameters and wheel base
/// off), and turns by heading_drift_radians_per_meter more per metre driven (the two wheels'
/// diameters differ).
struct OdometryBias {
  double translation_scale_error = 0.0;
  double rotation_scale_error = 0.0;
  double heading_drift_radians_per_meter = 0.0;
};

struct OdometryModelOptions {
  double translation_noise_per_meter = 0.05;       ///< stddev of translation error per metre driven
  double rotation_noise_per_radian = 0.05;         ///< stddev of heading error per radian turned
  double rotation_noise_per_meter_radians = 0.01;  ///< stddev of heading error per metre driven
  OdometryBias bias;
  /// After this distance driven the bias becomes bias_after_change (a load put on the robot, a
  /// tyre losing pressure); infinity: never.
  double bias_change_after_meters = std::numeric_limits<double>::infinity();
  OdometryBias bias_after_change;
  /// Wheel slip: on average this many events per 100 m driven. In an event the wheels spin for one
  /// scan period: the odometry reports slip_translation_meters more along the direction of travel
  /// and a turn drawn uniformly within +-slip_rotation_radians that did not happen.
  double slips_per_100_meters = 0.0;
  double slip_translation_meters = 0.3;
  double slip_rotation_radians = 0.1;
};

struct SimulatorOptions {
  LaserModelOptions laser;
  OdometryModelOptions odometry;
  bool with_odometry = true;
  double scan_period_seconds = 0.2;
  /// The time from one scan to the next is drawn from N(scan_period_seconds, this) (at least a
  /// tenth of the period): irregular stamps, as a busy logging computer writes them. The robot
  /// moves on continuously and the truth is its pose at the stamp.
  double scan_period_jitter_stddev_seconds = 0.0;
  double speed_meters_per_second = 0.6;
  double turn_rate_radians_per_second = 0.8;
  double start_time_seconds = 100.0;
  std::uint32_t seed = 42;
};

/// Drives a robot along the waypoints of a path (straight legs, turning on the spot toward the next
/// waypoint) and emits one frame per scan period: a ray-cast scan with noise and no-returns,
/// noisy odometry (accumulated, so it drifts like real wheels), and the exact pose kept as truth.
/// Same options and seed, same frames. The laser sits at the robot origin. The robot starts at the
/// first waypoint facing the second, and odometry starts at that true pose; the constructor throws
/// std::invalid_argument naming the field for invalid options or fewer than two waypoints.
class Simulator : public FrameSource {
 public:
  Simulator(World world, std::vector<Eigen::Vector2d> waypoints, SimulatorOptions options = {});

  bool Next(Frame& frame) override;

  /// Exact robot poses of every frame emitted so far, stamped as the frames are.
  const Trajectory& ground_truth() const { return ground_truth_; }
  const World& world() const { return world_; }

 private:
  /// Advances the true pose by one scan period: turn on the spot until facing the next waypoint,
  /// then drive straight to it. Returns false once the last waypoint has been reached.
  bool Advance(double dt_seconds);
  double NextScanPeriod();
  LaserScan CastScan(double time_seconds);
  Pose2 NoisyOdometryIncrement(const Pose2& true_increment);

  World world_;
  std::vector<Eigen::Vector2d> waypoints_;
  const SimulatorOptions options_;
  Trajectory ground_truth_;

  std::mt19937 laser_rng_;     ///< range noise and dropouts
  std::mt19937 odometry_rng_;  ///< separate, so scans do not depend on with_odometry
  std::mt19937 timing_rng_;    ///< scan period jitter
  Pose2 map_from_robot_;       ///< true pose
  Pose2 odom_from_robot_;      ///< accumulated noisy odometry; starts equal to the true pose
  std::size_t next_waypoint_ = 1;
  std::size_t frames_emitted_ = 0;
  double elapsed_seconds_ = 0.0;  ///< since the first frame
  double driven_meters_ = 0.0;    ///< true distance driven so far
};

/// The demo path through MakeDemoWorld(): one loop of the corridors and a pass through the hall,
/// returning near the start, about 120 m long.
std::vector<Eigen::Vector2d> MakeDemoPath();

/// Relations for evaluating a trajectory against exact truth, in the style of Kümmerle et al.:
/// every frame to the frame `step` later, plus pairs of frames that are far apart in time but
/// within `loop_distance_meters` of each other (a sample of them, deterministic: every 10th frame
/// with the earliest frame more than 50 frames later that is that close). Throws
/// std::invalid_argument for step < 1.
std::vector<Relation> RelationsFromTruth(const Trajectory& truth, int step = 1, double loop_distance_meters = 2.0);

/// Which relations RelationsBySeconds makes, by time rather than by frame count, so that logs of
/// lasers at 5 Hz and at 40 Hz are scored on the same pairs.
struct RelationSpec {
  double consecutive_seconds = 1.0;       ///< each pose to the first pose at least this much later
  double loop_min_seconds = 60.0;         ///< a loop pair is at least this far apart in time ...
  double loop_max_distance_meters = 2.5;  ///< ... and at most this far apart in space
  double loop_sample_seconds = 1.0;       ///< one pose per this interval looks for a loop partner
};

/// Exact relations from the truth: every pose to the first pose at least consecutive_seconds
/// later; and for one pose per loop_sample_seconds, the first pose at least loop_min_seconds
/// later that lies within loop_max_distance_meters (a revisit). Throws std::invalid_argument for
/// a spec field that is not positive.
std::vector<Relation> RelationsBySeconds(const Trajectory& truth, const RelationSpec& spec = {});

}  // namespace raslam::sim
