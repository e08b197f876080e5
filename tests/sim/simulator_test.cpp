#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <stdexcept>
#include <vector>

#include "raslam/sim/simulator.hpp"
#include "raslam/sim/world.hpp"
#include "test_support.hpp"

namespace raslam::sim {
namespace {

using testing::PosesNear;

std::vector<Frame> RunAll(Simulator& simulator) {
  std::vector<Frame> frames;
  Frame frame;
  while (simulator.Next(frame)) frames.push_back(frame);
  return frames;
}

double DistanceToSegment(const Eigen::Vector2d& p, const Wall& wall) {
  const Eigen::Vector2d edge = wall.to - wall.from;
  const double s = std::clamp((p - wall.from).dot(edge) / edge.squaredNorm(), 0.0, 1.0);
  return (p - (wall.from + s * edge)).norm();
}

double Clearance(const World& world, const Eigen::Vector2d& p) {
  double nearest = std::numeric_limits<double>::infinity();
  for (const Wall& wall : world.walls) nearest = std::min(nearest, DistanceToSegment(p, wall));
  for (const Pillar& pillar : world.pillars) {
    nearest = std::min(nearest, (p - pillar.center).norm() - pillar.radius_meters);
  }
  return nearest;
}

// One wall crossing the x axis at x = 2 (y in [-1, 1]), a longer one behind it at x = 6
// (y in [-4, 4]), and a pillar of radius 0.5 at (0, 5).
World SmallWorld() {
  World world;
  world.walls = {{{2.0, -1.0}, {2.0, 1.0}}, {{6.0, -4.0}, {6.0, 4.0}}};
  world.pillars = {{{0.0, 5.0}, 0.5}};
  return world;
}

TEST(CastRay, HitsTheNearestWallHeadOn) {
  const auto range = SmallWorld().CastRay({0.0, 0.0}, 0.0, 30.0);
  ASSERT_TRUE(range.has_value());
  EXPECT_NEAR(*range, 2.0, 1e-12);  // the wall at x = 6 is behind it
}

TEST(CastRay, HitsAWallObliquely) {
  // tan(angle) = 0.25 meets x = 2 at y = 0.5, range √(2² + 0.5²) = √4.25.
  const auto range = SmallWorld().CastRay({0.0, 0.0}, std::atan(0.25), 30.0);
  ASSERT_TRUE(range.has_value());
  EXPECT_NEAR(*range, std::sqrt(4.25), 1e-12);
}

TEST(CastRay, PassesBesideAShortWallToTheOneBehind) {
  // tan(angle) = 0.6 crosses x = 2 at y = 1.2, past the first wall's end, and meets x = 6 at
  // y = 3.6: range 6·√(1 + 0.36).
  const auto range = SmallWorld().CastRay({0.0, 0.0}, std::atan(0.6), 30.0);
  ASSERT_TRUE(range.has_value());
  EXPECT_NEAR(*range, 6.0 * std::sqrt(1.36), 1e-12);
}

TEST(CastRay, HitsTheFrontOfAPillar) {
  // Straight up the y axis to the circle centred at (0, 5), radius 0.5: 5 - 0.5.
  const auto up = SmallWorld().CastRay({0.0, 0.0}, M_PI / 2.0, 30.0);
  ASSERT_TRUE(up.has_value());
  EXPECT_NEAR(*up, 4.5, 1e-12);
  // From (0.3, 0) straight up: the chord at x = 0.3 enters at y = 5 - √(0.25 - 0.09) = 4.6.
  const auto offset = SmallWorld().CastRay({0.3, 0.0}, M_PI / 2.0, 30.0);
  ASSERT_TRUE(offset.has_value());
  EXPECT_NEAR(*offset, 4.6, 1e-12);
}

TEST(CastRay, MissesWhenNothingIsInTheWayOrInRange) {
  EXPECT_FALSE(SmallWorld().CastRay({0.0, 0.0}, M_PI, 30.0).has_value());        // nothing west
  EXPECT_FALSE(SmallWorld().CastRay({0.6, 0.0}, M_PI / 2.0, 30.0).has_value());  // beside pillar
  EXPECT_FALSE(SmallWorld().CastRay({0.0, 0.0}, 0.0, 1.99).has_value());         // wall at 2 m
  // tan = -0.7 passes x = 2 at y = -1.4 and x = 6 at y = -4.2, beyond both walls' ends.
  EXPECT_FALSE(SmallWorld().CastRay({0.0, 0.0}, -std::atan(0.7), 30.0).has_value());
}

// The demo run, simulated once for all the tests below.
class DemoRun : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    simulator_ = new Simulator(MakeDemoWorld(), MakeDemoPath());
    const auto start = std::chrono::steady_clock::now();
    frames_ = new std::vector<Frame>(RunAll(*simulator_));
    seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  static void TearDownTestSuite() {
    delete frames_;
    delete simulator_;
  }
  static const Trajectory& truth() { return simulator_->ground_truth(); }

  static Simulator* simulator_;
  static std::vector<Frame>* frames_;
  static double seconds_;
};
Simulator* DemoRun::simulator_ = nullptr;
std::vector<Frame>* DemoRun::frames_ = nullptr;
double DemoRun::seconds_ = 0.0;

double PathLength(const std::vector<Eigen::Vector2d>& path) {
  double length = 0.0;
  for (std::size_t i = 1; i < path.size(); ++i) length += (path[i] - path[i - 1]).norm();
  return length;
}

TEST(DemoWorld, IsABuildingOfAboutThirtyByTwentyMetres) {
  const World world = MakeDemoWorld();
  EXPECT_LT(world.walls.size(), 100u);
  EXPECT_GE(world.pillars.size(), 4u);
  EXPECT_LE(world.pillars.size(), 6u);
  Eigen::Vector2d low = world.walls[0].from, high = world.walls[0].from;
  for (const Wall& wall : world.walls) {
    low = low.cwiseMin(wall.from).cwiseMin(wall.to);
    high = high.cwiseMax(wall.from).cwiseMax(wall.to);
  }
  EXPECT_NEAR(high.x() - low.x(), 30.0, 1.0);
  EXPECT_NEAR(high.y() - low.y(), 20.0, 1.0);
  for (const Pillar& pillar : world.pillars) {
    EXPECT_GE(pillar.radius_meters, 0.15);
    EXPECT_LE(pillar.radius_meters, 0.4);
  }
}

TEST(DemoPath, IsAboutOneHundredTwentyMetresAndEndsNearTheStart) {
  const std::vector<Eigen::Vector2d> path = MakeDemoPath();
  EXPECT_NEAR(PathLength(path), 120.0, 5.0);
  EXPECT_LT((path.back() - path.front()).norm(), 2.0);
}

TEST(DemoPath, KeepsSixtyCentimetresFromEverySurface) {
  const World world = MakeDemoWorld();
  const std::vector<Eigen::Vector2d> path = MakeDemoPath();
  for (std::size_t i = 1; i < path.size(); ++i) {
    const Eigen::Vector2d leg = path[i] - path[i - 1];
    const int samples = static_cast<int>(std::ceil(leg.norm() / 0.02));
    for (int k = 0; k <= samples; ++k) {
      const Eigen::Vector2d p = path[i - 1] + (static_cast<double>(k) / samples) * leg;
      ASSERT_GE(Clearance(world, p), 0.6) << "leg " << i << " at (" << p.transpose() << ")";
    }
  }
}

TEST_F(DemoRun, TrueTrajectoryStaysClearOfWallsAndPillars) {
  ASSERT_EQ(truth().size(), frames_->size());
  for (const StampedPose& stamped : truth()) {
    ASSERT_GE(Clearance(simulator_->world(), stamped.pose.translation()), 0.5) << "at " << stamped.timestamp;
  }
}

TEST_F(DemoRun, EndsAtTheLastWaypointAfterAboutAThousandFrames) {
  EXPECT_GT(frames_->size(), 900u);
  EXPECT_LT(frames_->size(), 1400u);
  EXPECT_LT((truth().back().pose.translation() - MakeDemoPath().back()).norm(), 1e-9);
  Frame frame;
  EXPECT_FALSE(simulator_->Next(frame));  // stays finished
  EXPECT_EQ(truth().size(), frames_->size());
}

TEST_F(DemoRun, SimulatesWellUnderASecond) {
#ifdef NDEBUG
  // An optimised build takes about 70 ms; the bound leaves room for a loaded machine.
  EXPECT_LT(seconds_, 1.0) << frames_->size() << " frames took " << seconds_ << " s";
#else
  GTEST_SKIP() << "timing is only checked in optimised builds (this run took " << seconds_ << " s)";
#endif
}

TEST_F(DemoRun, ConsecutiveFramesMoveAtMostFifteenCentimetresAndPointTwoRadians) {
  double driven = 0.0;
  for (std::size_t k = 1; k < truth().size(); ++k) {
    const Pose2 step = Between(truth()[k - 1].pose, truth()[k].pose);
    EXPECT_LE(step.translation().norm(), 0.15 + 1e-12) << "frame " << k;
    EXPECT_LE(std::abs(step.theta()), 0.2 + 1e-12) << "frame " << k;
    driven += step.translation().norm();
  }
  EXPECT_NEAR(driven, PathLength(MakeDemoPath()), 1e-6);
}

TEST_F(DemoRun, FramesAreIndexedAndStampedEveryScanPeriod) {
  const std::vector<Frame>& frames = *frames_;
  EXPECT_EQ(frames[0].timestamp, "100.000000");
  EXPECT_EQ(frames[1].timestamp, "100.200000");
  EXPECT_EQ(frames[5].timestamp, "101.000000");
  for (std::size_t k = 0; k < frames.size(); ++k) {
    EXPECT_EQ(frames[k].index, k);
    EXPECT_NEAR(frames[k].time_seconds, 100.0 + 0.2 * static_cast<double>(k), 1e-9);
    EXPECT_EQ(truth()[k].timestamp, frames[k].timestamp);
    EXPECT_EQ(truth()[k].time_seconds, frames[k].time_seconds);
    EXPECT_TRUE(PosesNear(Pose2(), frames[k].robot_from_laser, 0.0, 0.0));
  }
}

TEST_F(DemoRun, ScansHaveTheConfiguredBeamsAndSomeDropouts) {
  const LaserModelOptions laser;
  std::size_t beams = 0, no_returns = 0, dropouts = 0;
  for (const Frame& frame : *frames_) {
    ASSERT_EQ(frame.scan.ranges_meters.size(), static_cast<std::size_t>(laser.beam_count));
    EXPECT_EQ(frame.scan.angle_min_radians, laser.angle_min_radians);
    EXPECT_EQ(frame.scan.angle_increment_radians, laser.angle_increment_radians);
    EXPECT_EQ(frame.scan.no_return_range_meters, laser.no_return_range_meters);
    for (const float range : frame.scan.ranges_meters) {
      ++beams;
      if (range >= frame.scan.no_return_range_meters) {
        EXPECT_EQ(range, static_cast<float>(laser.no_return_range_meters));
        ++no_returns;
      } else if (range == 0.0f) {
        ++dropouts;
      } else {
        EXPECT_GT(range, 0.0f);
        EXPECT_LT(range, laser.max_range_meters);
      }
    }
  }
  // 2 % dropouts, written as invalid readings (0 m), not as no-returns; the building is smaller
  // than the 30 m range, so no-returns are rare (beams out of open doors only).
  EXPECT_GT(dropouts, beams / 100);
  EXPECT_LT(dropouts, beams / 20);
  EXPECT_LT(no_returns, beams / 100);
}

TEST(Simulator, NoiseFreeScansAreTheRayCastAtTheTruePose) {
  SimulatorOptions options;
  options.laser.range_noise_stddev_meters = 0.0;
  options.laser.dropout_probability = 0.0;
  options.laser.max_range_meters = 8.0;  // the hall and corridors are longer: real no-returns
  options.laser.no_return_range_meters = 9.0;
  Simulator simulator(MakeDemoWorld(), MakeDemoPath(), options);
  const std::vector<Frame> frames = RunAll(simulator);
  std::size_t no_returns = 0;
  for (std::size_t k = 0; k < frames.size(); k += 37) {
    const Pose2& pose = simulator.ground_truth()[k].pose;
    for (int i = 0; i < options.laser.beam_count; ++i) {
      const double angle = pose.theta() + options.laser.angle_min_radians + i * options.laser.angle_increment_radians;
      const auto hit = simulator.world().CastRay(pose.translation(), angle, 8.0);
      const float range = frames[k].scan.ranges_meters[static_cast<std::size_t>(i)];
      if (hit) {
        EXPECT_FLOAT_EQ(range, static_cast<float>(*hit));
      } else {
        EXPECT_EQ(range, 9.0f);
        ++no_returns;
      }
    }
  }
  EXPECT_GT(no_returns, 0u);
}

bool SameFrames(const std::vector<Frame>& a, const std::vector<Frame>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t k = 0; k < a.size(); ++k) {
    const std::vector<float>& ra = a[k].scan.ranges_meters;
    const std::vector<float>& rb = b[k].scan.ranges_meters;
    if (a[k].timestamp != b[k].timestamp || ra.size() != rb.size() ||
        std::memcmp(ra.data(), rb.data(), ra.size() * sizeof(float)) != 0) {
      return false;
    }
    if (a[k].odom_from_robot.has_value() != b[k].odom_from_robot.has_value()) return false;
    if (a[k].odom_from_robot && a[k].odom_from_robot->vector() != b[k].odom_from_robot->vector()) {
      return false;
    }
  }
  return true;
}

TEST(Simulator, SameSeedGivesIdenticalFramesAndADifferentSeedDoesNot) {
  SimulatorOptions options;
  options.seed = 7;
  Simulator first(MakeDemoWorld(), MakeDemoPath(), options);
  Simulator second(MakeDemoWorld(), MakeDemoPath(), options);
  options.seed = 8;
  Simulator other(MakeDemoWorld(), MakeDemoPath(), options);
  const std::vector<Frame> a = RunAll(first), b = RunAll(second), c = RunAll(other);
  EXPECT_TRUE(SameFrames(a, b));
  ASSERT_EQ(a.size(), c.size());  // the motion itself is noise-free
  EXPECT_FALSE(SameFrames(a, c));
  std::size_t differing_scans = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    differing_scans += a[k].scan.ranges_meters != c[k].scan.ranges_meters ? 1 : 0;
  }
  EXPECT_EQ(differing_scans, a.size());
}

TEST_F(DemoRun, OdometryDriftsButStaysPlausible) {
  const std::vector<Frame>& frames = *frames_;
  const auto error_at = [&](std::size_t k) {
    return (frames[k].odom_from_robot->translation() - truth()[k].pose.translation()).norm();
  };
  for (const Frame& frame : frames) ASSERT_TRUE(frame.odom_from_robot.has_value());
  EXPECT_TRUE(PosesNear(truth()[0].pose, *frames[0].odom_from_robot, 0.0, 0.0));

  double early = 0.0, late = 0.0;
  const std::size_t tenth = frames.size() / 10;
  for (std::size_t k = 0; k < tenth; ++k) early = std::max(early, error_at(k));
  for (std::size_t k = frames.size() - tenth; k < frames.size(); ++k) {
    late = std::max(late, error_at(k));
  }
  const double final_error = error_at(frames.size() - 1);
  const double distance = PathLength(MakeDemoPath());
  EXPECT_GT(late, early);
  EXPECT_GT(final_error, 0.05);
  EXPECT_LT(final_error, 0.1 * distance);

  // Each increment is off, but only a little: 5 % of a 0.12 m step is 6 mm.
  double largest_step_error = 0.0;
  for (std::size_t k = 1; k < frames.size(); ++k) {
    const Pose2 odometry = Between(*frames[k - 1].odom_from_robot, *frames[k].odom_from_robot);
    const Pose2 exact = Between(truth()[k - 1].pose, truth()[k].pose);
    largest_step_error = std::max(largest_step_error, (odometry.translation() - exact.translation()).norm());
  }
  EXPECT_GT(largest_step_error, 0.0);
  EXPECT_LT(largest_step_error, 0.05);
}

TEST(Simulator, WithoutOdometryFramesCarryNoneAndTheScansAreUnchanged) {
  SimulatorOptions options;
  options.with_odometry = false;
  Simulator without(MakeDemoWorld(), MakeDemoPath(), options);
  Simulator with(MakeDemoWorld(), MakeDemoPath());
  const std::vector<Frame> a = RunAll(without), b = RunAll(with);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_FALSE(a[k].odom_from_robot.has_value());
    EXPECT_EQ(a[k].scan.ranges_meters, b[k].scan.ranges_meters);
  }
}

TEST(Simulator, RejectsInvalidOptionsNamingTheField) {
  SimulatorOptions options;
  options.scan_period_seconds = 0.0;
  try {
    Simulator simulator(MakeDemoWorld(), MakeDemoPath(), options);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("scan_period_seconds"), std::string::npos);
  }
  SimulatorOptions laser;
  laser.laser.no_return_range_meters = 10.0;  // below max_range_meters = 30
  EXPECT_THROW(Simulator(MakeDemoWorld(), MakeDemoPath(), laser), std::invalid_argument);
  EXPECT_THROW(Simulator(MakeDemoWorld(), {{0.0, 0.0}}), std::invalid_argument);
}

TEST_F(DemoRun, RelationsFromTruthAreTheExactRelativePoses) {
  const std::vector<Relation> relations = RelationsFromTruth(truth(), 3, 2.0);
  std::size_t consecutive = 0, long_range = 0;
  for (const Relation& relation : relations) {
    const auto find = [&](const std::string& timestamp) {
      return std::find_if(truth().begin(), truth().end(),
                          [&](const StampedPose& p) { return p.timestamp == timestamp; });
    };
    const auto first = find(relation.timestamp1), second = find(relation.timestamp2);
    ASSERT_NE(first, truth().end());
    ASSERT_NE(second, truth().end());
    EXPECT_TRUE(PosesNear(Between(first->pose, second->pose), relation.first_from_second, 1e-12, 1e-12));
    const auto gap = second - first;
    if (gap == 3) {
      ++consecutive;
    } else {
      EXPECT_GT(gap, 50);
      EXPECT_LE(relation.first_from_second.translation().norm(), 2.0);
      ++long_range;
    }
  }
  EXPECT_EQ(consecutive, truth().size() - 3);
  // The loop closes in the east corridor and the rooms are left the way they were entered.
  EXPECT_GT(long_range, 10u);
  EXPECT_THROW(RelationsFromTruth(truth(), 0), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------
// The robot and laser models beyond Gaussian noise: odometry bias (scale errors, heading drift, a
// change of bias), wheel slip, range-proportional noise, short returns, jittered stamps, walkers.

// A long room (x in [-5, 105], y in [-5, 5]) with a straight path along its axis and, when
// `with_turn`, a quarter turn to the left at x = 50 on the way.
World LongRoom() {
  World world;
  world.walls = {{{-5.0, -5.0}, {105.0, -5.0}},
                 {{105.0, -5.0}, {105.0, 5.0}},
                 {{105.0, 5.0}, {-5.0, 5.0}},
                 {{-5.0, 5.0}, {-5.0, -5.0}}};
  return world;
}

SimulatorOptions NoiseFree() {
  SimulatorOptions options;
  options.odometry.translation_noise_per_meter = 0.0;
  options.odometry.rotation_noise_per_radian = 0.0;
  options.odometry.rotation_noise_per_meter_radians = 0.0;
  options.laser.range_noise_stddev_meters = 0.0;
  options.laser.dropout_probability = 0.0;
  return options;
}

// Distance the odometry reports over the run: the sum of its increments' lengths.
double OdometryDistance(const std::vector<Frame>& frames) {
  double sum = 0.0;
  for (std::size_t k = 1; k < frames.size(); ++k)
    sum += Between(*frames[k - 1].odom_from_robot, *frames[k].odom_from_robot).translation().norm();
  return sum;
}

TEST(OdometryBias, ScaleErrorsStretchTheDistanceAndTheTurns) {
  SimulatorOptions options = NoiseFree();
  options.odometry.bias.translation_scale_error = 0.02;
  options.odometry.bias.rotation_scale_error = -0.03;
  Simulator simulator(LongRoom(), {{0.0, 0.0}, {50.0, 0.0}, {50.0, 3.0}}, options);
  const std::vector<Frame> frames = RunAll(simulator);
  EXPECT_NEAR(OdometryDistance(frames), 1.02 * 53.0, 1e-6);
  // The quarter turn at (50, 0) is reported as 0.97 of it.
  EXPECT_NEAR(frames.back().odom_from_robot->theta(), 0.97 * M_PI / 2.0, 1e-6);
  EXPECT_NEAR(simulator.ground_truth().back().pose.theta(), M_PI / 2.0, 1e-9);
}

TEST(OdometryBias, HeadingDriftTurnsTheOdometryPerMetreAndCanChangeMidRun) {
  SimulatorOptions options = NoiseFree();
  options.odometry.bias.heading_drift_radians_per_meter = 0.001;
  options.odometry.bias_change_after_meters = 40.0;
  options.odometry.bias_after_change.heading_drift_radians_per_meter = -0.002;
  options.odometry.bias_after_change.translation_scale_error = 0.05;
  Simulator simulator(LongRoom(), {{0.0, 0.0}, {100.0, 0.0}}, options);
  const std::vector<Frame> frames = RunAll(simulator);
  // 40 m at +1 mrad/m, then 60 m at -2 mrad/m; the change lands on a step boundary (0.12 m).
  const double step = options.speed_meters_per_second * options.scan_period_seconds;
  EXPECT_NEAR(frames.back().odom_from_robot->theta(), 0.04 - 0.12, 0.003 * step);
  EXPECT_NEAR(OdometryDistance(frames), 40.0 + 1.05 * 60.0, 0.05 * step + 1e-6);
}

TEST(OdometryBias, WheelSlipsAddDistanceAboutAsOftenAsAsked) {
  SimulatorOptions options = NoiseFree();
  options.odometry.slips_per_100_meters = 20.0;
  options.odometry.slip_translation_meters = 0.3;
  options.odometry.slip_rotation_radians = 0.1;
  Simulator simulator(LongRoom(), {{0.0, 0.0}, {100.0, 0.0}, {0.0, 0.0}}, options);
  const std::vector<Frame> frames = RunAll(simulator);
  std::size_t slips = 0;
  double extra_turn = 0.0;
  for (std::size_t k = 1; k < frames.size(); ++k) {
    const Pose2 reported = Between(*frames[k - 1].odom_from_robot, *frames[k].odom_from_robot);
    const Pose2 truth = Between(simulator.ground_truth()[k - 1].pose, simulator.ground_truth()[k].pose);
    const double excess = reported.translation().norm() - truth.translation().norm();
    if (excess > 1e-9) {
      ++slips;
      EXPECT_NEAR(excess, 0.3, 1e-9);
      extra_turn = std::max(extra_turn, std::abs(NormalizeAngle(reported.theta() - truth.theta())));
    }
  }
  // 200 m at 20 per 100 m: 40 expected; Poisson, 40 +- 3 sigma is about [21, 59].
  EXPECT_GE(slips, 21u);
  EXPECT_LE(slips, 59u);
  EXPECT_GT(extra_turn, 0.0);
  EXPECT_LE(extra_turn, 0.1 + 1e-12);
}

TEST(LaserModel, RangeNoiseGrowsWithTheRange) {
  SimulatorOptions options = NoiseFree();
  options.laser.range_noise_fraction_of_range = 0.01;
  // Creeping along 20 m in front of the wall at x = 105, the laser's centre beam on it.
  options.laser.max_range_meters = 40.0;
  options.laser.no_return_range_meters = 50.0;
  options.speed_meters_per_second = 0.05;
  Simulator simulator(LongRoom(), {{85.0, 0.0}, {85.5, 0.0}}, options);
  const std::vector<Frame> frames = RunAll(simulator);
  const std::size_t centre = static_cast<std::size_t>(options.laser.beam_count / 2);  // angle 0
  double sum = 0.0, sum_squares = 0.0;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const double truth = 105.0 - simulator.ground_truth()[k].pose.x();
    const double error = frames[k].scan.ranges_meters[centre] - truth;
    sum += error;
    sum_squares += error * error;
  }
  const double n = static_cast<double>(frames.size());
  ASSERT_GE(n, 40.0);
  const double stddev = std::sqrt(sum_squares / n - (sum / n) * (sum / n));
  EXPECT_NEAR(stddev, 0.01 * 19.75, 0.3 * 0.01 * 19.75);  // about 20 m: 0.2 m, within 30 % for ~50 draws
}

TEST(LaserModel, ShortReturnsFallBetweenFiveCentimetresAndTheSurface) {
  SimulatorOptions options = NoiseFree();
  options.laser.short_return_probability = 0.2;
  Simulator simulator(MakeDemoWorld(), MakeDemoPath(), options);
  const std::vector<Frame> frames = RunAll(simulator);
  std::size_t beams = 0, short_ones = 0;
  for (std::size_t k = 0; k < frames.size(); k += 10) {
    const Pose2& pose = simulator.ground_truth()[k].pose;
    for (int i = 0; i < options.laser.beam_count; ++i) {
      const double angle = pose.theta() + options.laser.angle_min_radians + i * options.laser.angle_increment_radians;
      const auto hit = simulator.world().CastRay(pose.translation(), angle, options.laser.max_range_meters);
      if (!hit || *hit < 1.0) continue;
      const float range = frames[k].scan.ranges_meters[static_cast<std::size_t>(i)];
      ++beams;
      EXPECT_GE(range, 0.05f);
      EXPECT_LE(range, static_cast<float>(*hit) + 1e-4f);
      short_ones += range < static_cast<float>(*hit) - 1e-3f;
    }
  }
  ASSERT_GT(beams, 10000u);
  EXPECT_NEAR(static_cast<double>(short_ones) / static_cast<double>(beams), 0.2, 0.02);
}

TEST(Simulator, JitteredStampsAreIrregularAndTheTruthIsThePoseAtTheStamp) {
  SimulatorOptions options = NoiseFree();
  options.scan_period_jitter_stddev_seconds = 0.02;
  Simulator simulator(LongRoom(), {{0.0, 0.0}, {60.0, 0.0}}, options);
  const std::vector<Frame> frames = RunAll(simulator);
  double sum = 0.0, sum_squares = 0.0;
  for (std::size_t k = 1; k < frames.size(); ++k) {
    const double dt = frames[k].time_seconds - frames[k - 1].time_seconds;
    sum += dt;
    sum_squares += dt * dt;
    // Straight ahead at constant speed: the true distance between stamps is speed x dt.
    const double moved = simulator.ground_truth()[k].pose.x() - simulator.ground_truth()[k - 1].pose.x();
    if (k + 1 < frames.size()) {  // the last step stops at the waypoint
      EXPECT_NEAR(moved, options.speed_meters_per_second * dt, 1e-9);
    }
    EXPECT_EQ(simulator.ground_truth()[k].time_seconds, frames[k].time_seconds);
  }
  const double n = static_cast<double>(frames.size() - 1);
  EXPECT_NEAR(sum / n, 0.2, 0.005);
  EXPECT_NEAR(std::sqrt(sum_squares / n - (sum / n) * (sum / n)), 0.02, 0.004);
}

TEST(Walker, WalksToTheEndOfItsPathAndBack) {
  Walker walker;
  walker.path = {{0.0, 0.0}, {3.0, 0.0}, {3.0, 4.0}};  // 7 m one way
  walker.speed_meters_per_second = 1.0;
  EXPECT_TRUE(walker.PositionAt(0.0).isApprox(Eigen::Vector2d(0.0, 0.0)));
  EXPECT_TRUE(walker.PositionAt(5.0).isApprox(Eigen::Vector2d(3.0, 2.0)));
  EXPECT_TRUE(walker.PositionAt(7.0).isApprox(Eigen::Vector2d(3.0, 4.0)));
  EXPECT_TRUE(walker.PositionAt(9.0).isApprox(Eigen::Vector2d(3.0, 2.0)));  // on the way back
  EXPECT_TRUE(walker.PositionAt(14.0).isApprox(Eigen::Vector2d(0.0, 0.0)));
  walker.start_offset_meters = 1.5;
  EXPECT_TRUE(walker.PositionAt(0.0).isApprox(Eigen::Vector2d(1.5, 0.0)));
}

TEST(Walker, TheLaserSeesAPersonCrossingInFrontAndNotAfterwards) {
  World world = LongRoom();
  Walker walker;
  walker.path = {{10.0, -4.0}, {10.0, 4.0}};  // crosses the robot's axis at x = 10 after 4 s
  walker.speed_meters_per_second = 1.0;
  world.walkers.push_back(walker);
  SimulatorOptions options = NoiseFree();
  options.laser.max_range_meters = 120.0;  // sees the far wall at x = 105
  options.laser.no_return_range_meters = 130.0;
  options.speed_meters_per_second = 0.05;  // nearly standing at x = 0
  Simulator simulator(world, {{0.0, 0.0}, {0.5, 0.0}}, options);
  const std::vector<Frame> frames = RunAll(simulator);
  const std::size_t centre = static_cast<std::size_t>(options.laser.beam_count / 2);
  const auto range_at = [&](double seconds) {
    const std::size_t k = static_cast<std::size_t>(std::lround(seconds / options.scan_period_seconds));
    return frames.at(k).scan.ranges_meters[centre] + simulator.ground_truth()[k].pose.x();
  };
  EXPECT_NEAR(range_at(4.0), 10.0 - walker.radius_meters, 1e-3);  // the person, in front
  EXPECT_NEAR(range_at(1.0), 105.0, 1e-3);                        // the far wall: the person is aside
  EXPECT_NEAR(range_at(8.0), 105.0, 1e-3);
}

TEST(Simulator, RejectsInvalidModelOptionsNamingTheField) {
  const auto message = [](const SimulatorOptions& options) {
    try {
      Simulator simulator(MakeDemoWorld(), MakeDemoPath(), options);
    } catch (const std::invalid_argument& error) {
      return std::string(error.what());
    }
    return std::string("no error");
  };
  SimulatorOptions options;
  options.odometry.bias.translation_scale_error = -1.0;
  EXPECT_NE(message(options).find("odometry.bias.translation_scale_error"), std::string::npos);
  options = {};
  options.odometry.bias_after_change.heading_drift_radians_per_meter = std::nan("");
  EXPECT_NE(message(options).find("odometry.bias_after_change.heading_drift"), std::string::npos);
  options = {};
  options.odometry.slips_per_100_meters = -1.0;
  EXPECT_NE(message(options).find("slips_per_100_meters"), std::string::npos);
  options = {};
  options.laser.short_return_probability = 1.5;
  EXPECT_NE(message(options).find("short_return_probability"), std::string::npos);
  options = {};
  options.laser.range_noise_fraction_of_range = -0.1;
  EXPECT_NE(message(options).find("range_noise_fraction_of_range"), std::string::npos);
  options = {};
  options.scan_period_jitter_stddev_seconds = -0.1;
  EXPECT_NE(message(options).find("scan_period_jitter_stddev_seconds"), std::string::npos);
}

TEST_F(DemoRun, RelationsBySecondsPairPosesOneSecondApartAndRevisitsAMinuteApart) {
  const Trajectory& truth = DemoRun::truth();
  const std::vector<Relation> relations = RelationsBySeconds(truth);
  std::map<std::string, std::size_t> index;
  for (std::size_t i = 0; i < truth.size(); ++i) index[truth[i].timestamp] = i;
  std::size_t consecutive = 0, loops = 0;
  for (const Relation& relation : relations) {
    const std::size_t i = index.at(relation.timestamp1), j = index.at(relation.timestamp2);
    ASSERT_LT(i, j);
    const double seconds = truth[j].time_seconds - truth[i].time_seconds;
    EXPECT_TRUE(PosesNear(Between(truth[i].pose, truth[j].pose), relation.first_from_second, 1e-12, 1e-12));
    if (seconds < 60.0) {
      ++consecutive;
      EXPECT_NEAR(
          seconds, 1.0,
          1e-6);  // at 0.2 s per scan, 1 s later exactly  // the first pose at least 1 s later: within a scan period
    } else {
      ++loops;
      EXPECT_LE((truth[j].pose.translation() - truth[i].pose.translation()).norm(), 2.5);
    }
  }
  // One per pose but those of the last second (5 frames at 0.2 s).
  EXPECT_EQ(consecutive, truth.size() - 5);
  EXPECT_GT(loops, 0u);  // the demo path comes back along its first corridor
  RelationSpec bad;
  bad.loop_min_seconds = 0.0;
  EXPECT_THROW(RelationsBySeconds(truth, bad), std::invalid_argument);
}

}  // namespace
}  // namespace raslam::sim
