#include "raslam/sim/simulator.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "raslam/core/require.hpp"

namespace raslam::sim {
namespace {

constexpr double kArrivalToleranceMeters = 1e-9;
// Below this heading error the robot stops turning and drives, snapping onto the leg's bearing.
constexpr double kHeadingToleranceRadians = 1e-3;
// RelationsFromTruth: every kLoopSampleEvery-th frame looks for a partner at least
// kLoopMinSeparationFrames later.
constexpr std::size_t kLoopSampleEvery = 10;
constexpr std::size_t kLoopMinSeparationFrames = 50;
// A spurious short return lies between this and the surface the beam looks at.
constexpr double kShortestReturnMeters = 0.05;
// Stamps that differ by this little are the same time (sums of periods round).
constexpr double kStampToleranceSeconds = 1e-6;

constexpr const char* kOptions = "SimulatorOptions";

void Validate(const SimulatorOptions& options, std::size_t waypoint_count) {
  if (waypoint_count < 2) throw std::invalid_argument("Simulator: waypoints needs at least 2 points");
  const LaserModelOptions& laser = options.laser;
  RequireOption(kOptions, laser.beam_count > 0, "laser.beam_count", "> 0");
  RequireOption(kOptions, laser.angle_increment_radians > 0.0, "laser.angle_increment_radians", "> 0");
  RequireOption(kOptions, laser.max_range_meters > 0.0, "laser.max_range_meters", "> 0");
  RequireOption(kOptions, laser.no_return_range_meters >= laser.max_range_meters, "laser.no_return_range_meters",
                ">= laser.max_range_meters");
  RequireOption(kOptions, laser.range_noise_stddev_meters >= 0.0, "laser.range_noise_stddev_meters", ">= 0");
  RequireOption(kOptions, laser.dropout_probability >= 0.0 && laser.dropout_probability <= 1.0,
                "laser.dropout_probability", "in [0, 1]");
  RequireOption(kOptions, laser.range_noise_fraction_of_range >= 0.0, "laser.range_noise_fraction_of_range", ">= 0");
  RequireOption(kOptions, laser.short_return_probability >= 0.0 && laser.short_return_probability <= 1.0,
                "laser.short_return_probability", "in [0, 1]");
  const OdometryModelOptions& odometry = options.odometry;
  RequireOption(kOptions, odometry.translation_noise_per_meter >= 0.0, "odometry.translation_noise_per_meter", ">= 0");
  RequireOption(kOptions, odometry.rotation_noise_per_radian >= 0.0, "odometry.rotation_noise_per_radian", ">= 0");
  RequireOption(kOptions, odometry.rotation_noise_per_meter_radians >= 0.0, "odometry.rotation_noise_per_meter_radians",
                ">= 0");
  for (const auto& [bias, name] : {std::pair{&odometry.bias, "odometry.bias"},
                                   std::pair{&odometry.bias_after_change, "odometry.bias_after_change"}}) {
    const std::string field(name);
    RequireOption(kOptions, std::isfinite(bias->translation_scale_error) && bias->translation_scale_error > -1.0,
                  field + ".translation_scale_error", "finite and > -1");
    RequireOption(kOptions, std::isfinite(bias->rotation_scale_error) && bias->rotation_scale_error > -1.0,
                  field + ".rotation_scale_error", "finite and > -1");
    RequireOption(kOptions, std::isfinite(bias->heading_drift_radians_per_meter),
                  field + ".heading_drift_radians_per_meter", "finite");
  }
  RequireOption(kOptions, odometry.bias_change_after_meters >= 0.0, "odometry.bias_change_after_meters", ">= 0");
  RequireOption(kOptions, odometry.slips_per_100_meters >= 0.0 && std::isfinite(odometry.slips_per_100_meters),
                "odometry.slips_per_100_meters", "finite and >= 0");
  RequireOption(kOptions, odometry.slip_translation_meters >= 0.0, "odometry.slip_translation_meters", ">= 0");
  RequireOption(kOptions, odometry.slip_rotation_radians >= 0.0, "odometry.slip_rotation_radians", ">= 0");
  RequireOption(kOptions, options.scan_period_seconds > 0.0, "scan_period_seconds", "> 0");
  RequireOption(kOptions, options.scan_period_jitter_stddev_seconds >= 0.0, "scan_period_jitter_stddev_seconds",
                ">= 0");
  RequireOption(kOptions, options.speed_meters_per_second > 0.0, "speed_meters_per_second", "> 0");
  RequireOption(kOptions, options.turn_rate_radians_per_second > 0.0, "turn_rate_radians_per_second", "> 0");
}

std::mt19937 MakeOdometryRng(std::uint32_t seed) {
  std::seed_seq sequence{seed, 0x6f646f6du};
  return std::mt19937(sequence);
}

std::mt19937 MakeTimingRng(std::uint32_t seed) {
  std::seed_seq sequence{seed, 0x74696d65u};
  return std::mt19937(sequence);
}

}  // namespace

Simulator::Simulator(World world, std::vector<Eigen::Vector2d> waypoints, SimulatorOptions options)
    : world_(std::move(world)),
      waypoints_(std::move(waypoints)),
      options_(options),
      laser_rng_(options.seed),
      odometry_rng_(MakeOdometryRng(options.seed)),
      timing_rng_(MakeTimingRng(options.seed)) {
  Validate(options_, waypoints_.size());
  const Eigen::Vector2d first_leg = waypoints_[1] - waypoints_[0];
  map_from_robot_ = Pose2(waypoints_[0].x(), waypoints_[0].y(), std::atan2(first_leg.y(), first_leg.x()));
  odom_from_robot_ = map_from_robot_;
}

bool Simulator::Next(Frame& frame) {
  if (frames_emitted_ > 0) {
    const Pose2 previous = map_from_robot_;
    const double dt = NextScanPeriod();
    if (!Advance(dt)) return false;
    elapsed_seconds_ += dt;
    const Pose2 true_increment = Between(previous, map_from_robot_);
    if (options_.with_odometry) odom_from_robot_ = odom_from_robot_ * NoisyOdometryIncrement(true_increment);
    driven_meters_ += true_increment.translation().norm();
  }

  frame = Frame{};
  frame.index = frames_emitted_;
  // Without jitter the stamps are multiples of the period exactly (no summed rounding).
  frame.time_seconds =
      options_.scan_period_jitter_stddev_seconds > 0.0
          ? options_.start_time_seconds + elapsed_seconds_
          : options_.start_time_seconds + static_cast<double>(frames_emitted_) * options_.scan_period_seconds;
  char text[64];
  std::snprintf(text, sizeof(text), "%.6f", frame.time_seconds);
  frame.timestamp = text;
  frame.scan = CastScan(elapsed_seconds_);
  frame.robot_from_laser = Pose2();
  if (options_.with_odometry) frame.odom_from_robot = odom_from_robot_;

  ground_truth_.push_back({frame.timestamp, frame.time_seconds, map_from_robot_});
  ++frames_emitted_;
  return true;
}

double Simulator::NextScanPeriod() {
  const double period = options_.scan_period_seconds;
  if (options_.scan_period_jitter_stddev_seconds <= 0.0) return period;
  std::normal_distribution<double> jitter(period, options_.scan_period_jitter_stddev_seconds);
  return std::max(0.1 * period, jitter(timing_rng_));
}

bool Simulator::Advance(double dt) {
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
      map_from_robot_ = Pose2(map_from_robot_.x(), map_from_robot_.y(), map_from_robot_.theta() + turn);
      return true;
    }
    const double step = options_.speed_meters_per_second * dt;
    if (step >= distance) {
      map_from_robot_ = Pose2(target.x(), target.y(), bearing);
      ++next_waypoint_;
    } else {
      const Eigen::Vector2d position = map_from_robot_.translation() + (step / distance) * to_target;
      map_from_robot_ = Pose2(position.x(), position.y(), bearing);
    }
    return true;
  }
  return false;
}

LaserScan Simulator::CastScan(double time_seconds) {
  const LaserModelOptions& laser = options_.laser;
  LaserScan scan;
  scan.angle_min_radians = laser.angle_min_radians;
  scan.angle_increment_radians = laser.angle_increment_radians;
  scan.no_return_range_meters = laser.no_return_range_meters;
  scan.ranges_meters.reserve(static_cast<std::size_t>(laser.beam_count));

  std::normal_distribution<double> unit_normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const Eigen::Vector2d origin = map_from_robot_.translation();  // the laser sits at the robot
  const std::vector<Pillar> walkers = world_.WalkersAt(time_seconds);
  const std::vector<Pillar>* moving = walkers.empty() ? nullptr : &walkers;
  for (int i = 0; i < laser.beam_count; ++i) {
    const double angle =
        map_from_robot_.theta() + laser.angle_min_radians + static_cast<double>(i) * laser.angle_increment_radians;
    const std::optional<double> hit = world_.CastRay(origin, angle, laser.max_range_meters, moving);
    // These draws happen for every beam, so the random stream does not depend on the world; the
    // short-return draws only when short returns are on, so that runs without them stay as they were.
    const double unit_noise = unit_normal(laser_rng_);
    const bool dropout = uniform(laser_rng_) < laser.dropout_probability;
    const bool short_return =
        laser.short_return_probability > 0.0 && uniform(laser_rng_) < laser.short_return_probability;
    const double short_fraction = short_return ? uniform(laser_rng_) : 0.0;
    double range = laser.no_return_range_meters;
    if (dropout) {
      range = 0.0;
    } else if (hit) {
      const double sigma = laser.range_noise_stddev_meters + laser.range_noise_fraction_of_range * *hit;
      const double noisy = std::max(0.0, *hit + sigma * unit_noise);
      if (noisy < laser.max_range_meters) range = noisy;
      if (short_return) range = kShortestReturnMeters + short_fraction * std::max(0.0, *hit - kShortestReturnMeters);
    }
    scan.ranges_meters.push_back(static_cast<float>(range));
  }
  return scan;
}

// The true increment, biased (scale errors and heading drift; the bias in force for the distance
// driven so far), with independent Gaussian errors whose standard deviations grow with the
// distance driven and the angle turned in this step, and now and then a wheel slip.
Pose2 Simulator::NoisyOdometryIncrement(const Pose2& true_increment) {
  const OdometryModelOptions& model = options_.odometry;
  const OdometryBias& bias = driven_meters_ < model.bias_change_after_meters ? model.bias : model.bias_after_change;
  const double distance = true_increment.translation().norm();
  const double rotation = std::abs(true_increment.theta());
  const double translation_sigma = model.translation_noise_per_meter * distance;
  const double rotation_sigma =
      std::hypot(model.rotation_noise_per_radian * rotation, model.rotation_noise_per_meter_radians * distance);
  const double scale = 1.0 + bias.translation_scale_error;
  const double biased_theta =
      (1.0 + bias.rotation_scale_error) * true_increment.theta() + bias.heading_drift_radians_per_meter * distance;
  std::normal_distribution<double> unit_normal(0.0, 1.0);
  double x = scale * true_increment.x() + translation_sigma * unit_normal(odometry_rng_);
  double y = scale * true_increment.y() + translation_sigma * unit_normal(odometry_rng_);
  double theta = biased_theta + rotation_sigma * unit_normal(odometry_rng_);
  if (model.slips_per_100_meters > 0.0 && distance > 0.0) {
    std::uniform_real_distribution<double> uniform(0.0, 1.0);
    const bool slip = uniform(odometry_rng_) < model.slips_per_100_meters * distance / 100.0;
    const double turn = slip ? model.slip_rotation_radians * (2.0 * uniform(odometry_rng_) - 1.0) : 0.0;
    if (slip) {
      const Eigen::Vector2d along = true_increment.translation() / distance;
      x += model.slip_translation_meters * along.x();
      y += model.slip_translation_meters * along.y();
      theta += turn;
    }
  }
  return Pose2(x, y, theta);
}

// Starts in the east corridor heading north, goes round the loop counter-clockwise with a visit
// to the north-west and south-west rooms, crosses the hall in an S between the pillars, and comes
// back down the east corridor to 1 m from the start. 122 m.
std::vector<Eigen::Vector2d> MakeDemoPath() {
  return {{18.75, 7.0}, {18.75, 18.75}, {6.25, 18.75}, {6.25, 14.0},  {6.25, 18.75},  {1.25, 18.75},
          {1.25, 6.0},  {5.0, 6.0},     {1.25, 6.0},   {1.25, 1.25},  {18.75, 1.25},  {18.75, 4.25},
          {28.0, 4.25}, {28.0, 10.0},   {22.5, 10.0},  {22.5, 15.75}, {18.75, 15.75}, {18.75, 8.0}};
}

std::vector<Relation> RelationsFromTruth(const Trajectory& truth, int step, double loop_distance_meters) {
  if (step < 1) throw std::invalid_argument("RelationsFromTruth: step must be >= 1");
  if (!(loop_distance_meters >= 0.0)) {
    throw std::invalid_argument("RelationsFromTruth: loop_distance_meters must be >= 0");
  }
  std::vector<Relation> relations;
  const std::size_t gap = static_cast<std::size_t>(step);
  for (std::size_t i = 0; i + gap < truth.size(); ++i) {
    relations.push_back({truth[i].timestamp, truth[i + gap].timestamp, Between(truth[i].pose, truth[i + gap].pose)});
  }
  for (std::size_t i = 0; i < truth.size(); i += kLoopSampleEvery) {
    for (std::size_t j = i + kLoopMinSeparationFrames + 1; j < truth.size(); ++j) {
      const double distance = (truth[j].pose.translation() - truth[i].pose.translation()).norm();
      if (distance <= loop_distance_meters) {
        relations.push_back({truth[i].timestamp, truth[j].timestamp, Between(truth[i].pose, truth[j].pose)});
        break;
      }
    }
  }
  return relations;
}

std::vector<Relation> RelationsBySeconds(const Trajectory& truth, const RelationSpec& spec) {
  const auto require_positive = [](double value, const char* field) {
    if (!(value > 0.0) || !std::isfinite(value)) {
      throw std::invalid_argument(std::string("RelationSpec.") + field + " must be finite and > 0");
    }
  };
  require_positive(spec.consecutive_seconds, "consecutive_seconds");
  require_positive(spec.loop_min_seconds, "loop_min_seconds");
  require_positive(spec.loop_max_distance_meters, "loop_max_distance_meters");
  require_positive(spec.loop_sample_seconds, "loop_sample_seconds");
  const auto relation = [&truth](std::size_t i, std::size_t j) {
    return Relation{truth[i].timestamp, truth[j].timestamp, Between(truth[i].pose, truth[j].pose)};
  };
  std::vector<Relation> relations;
  std::size_t j = 0;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    j = std::max(j, i + 1);
    while (j < truth.size() &&
           truth[j].time_seconds - truth[i].time_seconds < spec.consecutive_seconds - kStampToleranceSeconds)
      ++j;
    if (j == truth.size()) break;
    relations.push_back(relation(i, j));
  }
  double next_sample_seconds = truth.empty() ? 0.0 : truth.front().time_seconds;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    if (truth[i].time_seconds < next_sample_seconds) continue;
    next_sample_seconds = truth[i].time_seconds + spec.loop_sample_seconds;
    for (std::size_t k = i + 1; k < truth.size(); ++k) {
      if (truth[k].time_seconds - truth[i].time_seconds < spec.loop_min_seconds) continue;
      if ((truth[k].pose.translation() - truth[i].pose.translation()).norm() <= spec.loop_max_distance_meters) {
        relations.push_back(relation(i, k));
        break;
      }
    }
  }
  return relations;
}

}  // namespace raslam::sim
