#include "raslam/sim/simulator.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <utility>

namespace raslam::sim {
namespace {

constexpr double kArrivalToleranceMeters = 1e-9;
// Below this heading error the robot stops turning and drives, snapping onto the leg's bearing.
constexpr double kHeadingToleranceRadians = 1e-3;
// RelationsFromTruth: every kLoopSampleEvery-th frame looks for a partner at least
// kLoopMinSeparationFrames later.
constexpr std::size_t kLoopSampleEvery = 10;
constexpr std::size_t kLoopMinSeparationFrames = 50;

void Require(bool ok, const std::string& field, const std::string& requirement) {
  if (!ok) throw std::invalid_argument("SimulatorOptions." + field + " must be " + requirement);
}

void Validate(const SimulatorOptions& options, std::size_t waypoint_count) {
  if (waypoint_count < 2) throw std::invalid_argument("Simulator: waypoints needs at least 2 points");
  const LaserModelOptions& laser = options.laser;
  Require(laser.beam_count > 0, "laser.beam_count", "> 0");
  Require(laser.angle_increment_radians > 0.0, "laser.angle_increment_radians", "> 0");
  Require(laser.max_range_meters > 0.0, "laser.max_range_meters", "> 0");
  Require(laser.no_return_range_meters >= laser.max_range_meters, "laser.no_return_range_meters",
          ">= laser.max_range_meters");
  Require(laser.range_noise_stddev_meters >= 0.0, "laser.range_noise_stddev_meters", ">= 0");
  Require(laser.dropout_probability >= 0.0 && laser.dropout_probability <= 1.0,
          "laser.dropout_probability", "in [0, 1]");
  const OdometryModelOptions& odometry = options.odometry;
  Require(odometry.translation_noise_per_meter >= 0.0, "odometry.translation_noise_per_meter",
          ">= 0");
  Require(odometry.rotation_noise_per_radian >= 0.0, "odometry.rotation_noise_per_radian", ">= 0");
  Require(odometry.rotation_noise_per_meter_radians >= 0.0,
          "odometry.rotation_noise_per_meter_radians", ">= 0");
  Require(options.scan_period_seconds > 0.0, "scan_period_seconds", "> 0");
  Require(options.speed_meters_per_second > 0.0, "speed_meters_per_second", "> 0");
  Require(options.turn_rate_radians_per_second > 0.0, "turn_rate_radians_per_second", "> 0");
}

std::mt19937 MakeOdometryRng(std::uint32_t seed) {
  std::seed_seq sequence{seed, 0x6f646f6du};
  return std::mt19937(sequence);
}

}  // namespace

Simulator::Simulator(World world, std::vector<Eigen::Vector2d> waypoints, SimulatorOptions options)
    : world_(std::move(world)),
      waypoints_(std::move(waypoints)),
      options_(options),
      laser_rng_(options.seed),
      odometry_rng_(MakeOdometryRng(options.seed)) {
  Validate(options_, waypoints_.size());
  const Eigen::Vector2d first_leg = waypoints_[1] - waypoints_[0];
  map_from_robot_ = Pose2(waypoints_[0].x(), waypoints_[0].y(),
                          std::atan2(first_leg.y(), first_leg.x()));
  odom_from_robot_ = map_from_robot_;
}

bool Simulator::Next(Frame& frame) {
  if (frames_emitted_ > 0) {
    const Pose2 previous = map_from_robot_;
    if (!Advance()) return false;
    if (options_.with_odometry) {
      odom_from_robot_ =
          odom_from_robot_ * NoisyOdometryIncrement(Between(previous, map_from_robot_));
    }
  }

  frame = Frame{};
  frame.index = frames_emitted_;
  frame.time_seconds = options_.start_time_seconds +
                       static_cast<double>(frames_emitted_) * options_.scan_period_seconds;
  char text[64];
  std::snprintf(text, sizeof(text), "%.6f", frame.time_seconds);
  frame.timestamp = text;
  frame.scan = CastScan();
  frame.robot_from_laser = Pose2();
  if (options_.with_odometry) frame.odom_from_robot = odom_from_robot_;

  ground_truth_.push_back({frame.timestamp, frame.time_seconds, map_from_robot_});
  ++frames_emitted_;
  return true;
}

bool Simulator::Advance() {
  const double dt = options_.scan_period_seconds;
  while (next_waypoint_ < waypoints_.size()) {
    const Eigen::Vector2d& target = waypoints_[next_waypoint_];
    const Eigen::Vector2d to_target = target - map_from_robot_.translation();
    const double distance = to_target.norm();
    if (distance < kArrivalToleranceMeters) {
      ++next_waypoint_;
      continue;
    }
    const double bearing = std::atan2(to_target.y(), to_target.x());
    const double heading_error = NormalizeAngle(bearing - map_from_robot_.theta());
    if (std::abs(heading_error) > kHeadingToleranceRadians) {
      const double max_turn = options_.turn_rate_radians_per_second * dt;
      const double turn = std::clamp(heading_error, -max_turn, max_turn);
      map_from_robot_ =
          Pose2(map_from_robot_.x(), map_from_robot_.y(), map_from_robot_.theta() + turn);
      return true;
    }
    const double step = options_.speed_meters_per_second * dt;
    if (step >= distance) {
      map_from_robot_ = Pose2(target.x(), target.y(), bearing);
      ++next_waypoint_;
    } else {
      const Eigen::Vector2d position =
          map_from_robot_.translation() + (step / distance) * to_target;
      map_from_robot_ = Pose2(position.x(), position.y(), bearing);
    }
    return true;
  }
  return false;
}

LaserScan Simulator::CastScan() {
  const LaserModelOptions& laser = options_.laser;
  LaserScan scan;
  scan.angle_min_radians = laser.angle_min_radians;
  scan.angle_increment_radians = laser.angle_increment_radians;
  scan.no_return_range_meters = laser.no_return_range_meters;
  scan.ranges_meters.reserve(static_cast<std::size_t>(laser.beam_count));

  std::normal_distribution<double> unit_normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const Eigen::Vector2d origin = map_from_robot_.translation();  // the laser sits at the robot
  for (int i = 0; i < laser.beam_count; ++i) {
    const double angle = map_from_robot_.theta() + laser.angle_min_radians +
                         static_cast<double>(i) * laser.angle_increment_radians;
    const std::optional<double> hit = world_.CastRay(origin, angle, laser.max_range_meters);
    // Both draws happen for every beam, so the random stream does not depend on the world.
    const double noise = laser.range_noise_stddev_meters * unit_normal(laser_rng_);
    const bool dropout = uniform(laser_rng_) < laser.dropout_probability;
    double range = laser.no_return_range_meters;
    if (dropout) {
      range = 0.0;
    } else if (hit) {
      const double noisy = std::max(0.0, *hit + noise);
      if (noisy < laser.max_range_meters) range = noisy;
    }
    scan.ranges_meters.push_back(static_cast<float>(range));
  }
  return scan;
}

// The true increment with independent Gaussian errors whose standard deviations grow with the
// distance driven and the angle turned in this step.
Pose2 Simulator::NoisyOdometryIncrement(const Pose2& true_increment) {
  const OdometryModelOptions& model = options_.odometry;
  const double distance = true_increment.translation().norm();
  const double rotation = std::abs(true_increment.theta());
  const double translation_sigma = model.translation_noise_per_meter * distance;
  const double rotation_sigma = std::hypot(model.rotation_noise_per_radian * rotation,
                                           model.rotation_noise_per_meter_radians * distance);
  std::normal_distribution<double> unit_normal(0.0, 1.0);
  const double x = true_increment.x() + translation_sigma * unit_normal(odometry_rng_);
  const double y = true_increment.y() + translation_sigma * unit_normal(odometry_rng_);
  const double theta = true_increment.theta() + rotation_sigma * unit_normal(odometry_rng_);
  return Pose2(x, y, theta);
}

// Starts in the east corridor heading north, goes round the loop counter-clockwise with a visit
// to the north-west and south-west rooms, crosses the hall in an S between the pillars, and comes
// back down the east corridor to 1 m from the start. 122 m.
std::vector<Eigen::Vector2d> MakeDemoPath() {
  return {{18.75, 7.0},  {18.75, 18.75}, {6.25, 18.75}, {6.25, 14.0},  {6.25, 18.75},
          {1.25, 18.75}, {1.25, 6.0},    {5.0, 6.0},    {1.25, 6.0},   {1.25, 1.25},
          {18.75, 1.25}, {18.75, 4.25},  {28.0, 4.25},  {28.0, 10.0},  {22.5, 10.0},
          {22.5, 15.75}, {18.75, 15.75}, {18.75, 8.0}};
}

std::vector<Relation> RelationsFromTruth(const Trajectory& truth, int step,
                                         double loop_distance_meters) {
  if (step < 1) throw std::invalid_argument("RelationsFromTruth: step must be >= 1");
  if (!(loop_distance_meters >= 0.0)) {
    throw std::invalid_argument("RelationsFromTruth: loop_distance_meters must be >= 0");
  }
  std::vector<Relation> relations;
  const std::size_t gap = static_cast<std::size_t>(step);
  for (std::size_t i = 0; i + gap < truth.size(); ++i) {
    relations.push_back({truth[i].timestamp, truth[i + gap].timestamp,
                         Between(truth[i].pose, truth[i + gap].pose)});
  }
  for (std::size_t i = 0; i < truth.size(); i += kLoopSampleEvery) {
    for (std::size_t j = i + kLoopMinSeparationFrames + 1; j < truth.size(); ++j) {
      const double distance =
          (truth[j].pose.translation() - truth[i].pose.translation()).norm();
      if (distance <= loop_distance_meters) {
        relations.push_back(
            {truth[i].timestamp, truth[j].timestamp, Between(truth[i].pose, truth[j].pose)});
        break;
      }
    }
  }
  return relations;
}

}  // namespace raslam::sim
