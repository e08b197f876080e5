// Faults in the input. Each test breaks the simulated building's run in one way and checks that
// the run finishes, that RunSummary::faults names what happened, and that the error stays within
// what the fault should cost: no more than the unbroken run where the fault takes nothing the
// run needs (a rejected odometry jump, NaN odometry), else the measured figure of BENCHMARKS.md's
// faults table plus 10 % (kSlack).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <random>

#include "raslam/eval/relation_metric.hpp"
#include "raslam/pipeline/runner.hpp"
#include "raslam/sim/simulator.hpp"

namespace raslam::pipeline {
namespace {

/// The simulator with faults: `drop` removes a frame from the stream, `change` edits one that
/// stays. Keeps the truth of the frames it lets through.
class FaultySource : public FrameSource {
 public:
  FaultySource(sim::Simulator& simulator, std::function<bool(const Frame&)> drop, std::function<void(Frame&)> change)
      : simulator_(simulator), drop_(std::move(drop)), change_(std::move(change)) {}

  bool Next(Frame& frame) override {
    while (simulator_.Next(frame)) {
      if (drop_ && drop_(frame)) continue;
      truth_.push_back(simulator_.ground_truth().back());
      frame.index = emitted_++;
      if (change_) change_(frame);
      return true;
    }
    return false;
  }

  const Trajectory& truth() const { return truth_; }

 private:
  sim::Simulator& simulator_;
  std::function<bool(const Frame&)> drop_;
  std::function<void(Frame&)> change_;
  Trajectory truth_;
  std::size_t emitted_ = 0;
};

struct FaultRun {
  RunSummary summary;
  Trajectory truth;                        ///< of the frames the source let through
  double relation_error_meters = 0.0;      ///< sim::RelationsFromTruth, mean translation
  double max_position_error_meters = 0.0;  ///< against the truth, in the start's frame
};

/// Mean translational error of the relations between consecutive frames, leaving out the ones
/// that span more than `max_interval_seconds` (a gap): how consistent the map is locally.
double LocalErrorMeters(const FaultRun& run, double max_interval_seconds) {
  std::vector<Relation> relations;
  for (const Relation& r : sim::RelationsFromTruth(run.truth, 1, 0.0)) {
    const auto at = [&](const std::string& stamp) {
      return std::find_if(run.truth.begin(), run.truth.end(),
                          [&](const StampedPose& p) { return p.timestamp == stamp; });
    };
    if (at(r.timestamp2)->time_seconds - at(r.timestamp1)->time_seconds <= max_interval_seconds) relations.push_back(r);
  }
  return eval::EvaluateRelations(relations, run.summary.laser_trajectory).translation_meters.mean;
}

std::size_t IntervalsLongerThan(const Trajectory& truth, double seconds) {
  std::size_t n = 0;
  for (std::size_t i = 1; i < truth.size(); ++i) n += truth[i].time_seconds - truth[i - 1].time_seconds > seconds;
  return n;
}

FaultRun RunWithFaults(sim::World world, std::vector<Eigen::Vector2d> path, sim::SimulatorOptions sim_options,
                       Mode mode, std::function<bool(const Frame&)> drop, std::function<void(Frame&)> change,
                       RunOptions options = {}) {
  sim::Simulator simulator(std::move(world), std::move(path), sim_options);
  FaultySource source(simulator, std::move(drop), std::move(change));
  options.mode = mode;
  FaultRun run;
  run.summary = Run(source, options);
  run.truth = source.truth();
  const Trajectory& truth = run.truth;
  EXPECT_EQ(run.summary.laser_trajectory.size(), truth.size());
  run.relation_error_meters =
      eval::EvaluateRelations(sim::RelationsFromTruth(truth), run.summary.laser_trajectory).translation_meters.mean;
  // The map frame is the first pose: truth = truth[0] * estimate.
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const Pose2 estimate = truth.front().pose * run.summary.laser_trajectory[i].pose;
    run.max_position_error_meters =
        std::max(run.max_position_error_meters, (estimate.translation() - truth[i].pose.translation()).norm());
  }
  std::printf(
      "  %s, %s odometry: relation error %.4f m, max position error %.3f m, %zu degenerate matches, faults: "
      "%zu gaps, %zu blind scans, %zu NaN odometry, %zu odometry jumps\n",
      ToString(mode).c_str(), sim_options.with_odometry ? "with" : "without", run.relation_error_meters,
      run.max_position_error_meters, run.summary.degenerate_matches, run.summary.faults.time_gaps,
      run.summary.faults.scans_without_returns, run.summary.faults.non_finite_odometry,
      run.summary.faults.odometry_jumps);
  return run;
}

FaultRun RunDemoWithFaults(bool with_odometry, Mode mode, std::function<bool(const Frame&)> drop,
                           std::function<void(Frame&)> change = {}) {
  sim::SimulatorOptions sim_options;
  sim_options.with_odometry = with_odometry;
  return RunWithFaults(sim::MakeDemoWorld(), sim::MakeDemoPath(), sim_options, mode, std::move(drop),
                       std::move(change));
}

const char* OdometryName(bool with_odometry) { return with_odometry ? "with odometry" : "without odometry"; }

constexpr double kSlack = 1.10;  ///< over a measured figure

/// The same run without a fault, mode raslam: 0.0034 m / 0.045 m with odometry, 0.0038 m / 0.046 m
/// without.
const FaultRun& Unbroken(bool with_odometry) {
  const auto unbroken = [](bool odometry) {
    std::printf("  the unbroken run:\n");
    return RunDemoWithFaults(odometry, Mode::kRaslam, {});
  };
  static const FaultRun with = unbroken(true);
  static const FaultRun without = unbroken(false);
  return with_odometry ? with : without;
}

// A third of the scans lost at random: longer intervals, and where several in a row are lost
// a gap of more than 1 s, which the report counts. Measured: relation error 0.0035 / 0.0051 m,
// max position error 0.048 / 0.335 m with / without odometry (unbroken: 0.0034 / 0.045 m and
// 0.0038 / 0.046 m).
TEST(Faults, DroppedScans) {
  for (const bool with_odometry : {true, false}) {
    std::mt19937 rng(7);
    std::bernoulli_distribution lost(1.0 / 3.0);
    const FaultRun run = RunDemoWithFaults(with_odometry, Mode::kRaslam,
                                           [&](const Frame& frame) { return frame.index > 0 && lost(rng); });
    SCOPED_TRACE(OdometryName(with_odometry));
    EXPECT_EQ(run.summary.faults.time_gaps, IntervalsLongerThan(run.truth, RunOptions{}.scan_match.gap_seconds));
    EXPECT_GT(run.summary.faults.time_gaps, 0u);
    // With odometry nothing is lost but scans: as good as the unbroken run. Without, the
    // constant-velocity prediction spans longer intervals.
    EXPECT_LE(run.relation_error_meters, kSlack * (with_odometry ? Unbroken(true).relation_error_meters : 0.0051));
    EXPECT_LE(run.max_position_error_meters, kSlack * (with_odometry ? 0.048 : 0.335));
  }
}

// The log stops for 30 s while the robot drives on (about 15 m of the path, two corners). With
// odometry the increment across the gap carries the pose; the scan after it falls in a part of
// the building not mapped yet, so neither ICP nor the grid can check it, and the odometry's own
// error across the gap (0.08 rad) stays in the map until the loop closes.
// Measured: raslam+lc relation error 0.0042 m, max position error 0.364 m; raslam (no loop
// closure) 0.0166 m and 2.366 m; locally (relations of at most 1 s) 0.0036 and 0.0034 m (the
// unbroken run: 0.0032 m).
TEST(Faults, ThirtySecondGapWithOdometry) {
  for (const Mode mode : {Mode::kRaslamLc, Mode::kRaslam}) {
    double gap_start = 0.0;
    const FaultRun run = RunDemoWithFaults(true, mode, [&](const Frame& frame) {
      if (frame.index == 0) gap_start = frame.time_seconds + 60.0;
      return frame.time_seconds > gap_start && frame.time_seconds < gap_start + 30.0;
    });
    SCOPED_TRACE(ToString(mode));
    EXPECT_EQ(run.summary.faults.time_gaps, 1u);
    EXPECT_NEAR(run.summary.faults.longest_interval_seconds, 30.0, 0.5);
    const double local = LocalErrorMeters(run, 1.0);
    std::printf("  local error %.4f m\n", local);
    EXPECT_LE(local, kSlack * (mode == Mode::kRaslamLc ? 0.0036 : 0.0034));
    EXPECT_LE(run.relation_error_meters, kSlack * (mode == Mode::kRaslamLc ? 0.0042 : 0.0166));
    EXPECT_LE(run.max_position_error_meters, kSlack * (mode == Mode::kRaslamLc ? 0.364 : 2.366));
  }
}

// Without odometry nothing tells where the robot went in those 30 s; finding it again is
// relocalization (issue 7). The run goes on, reports the gap, and the map stays locally
// consistent on both sides of it. Measured: local error 0.0038 m (the whole run's relation
// error, relations across the gap included, 0.22 m).
TEST(Faults, ThirtySecondGapWithoutOdometry) {
  double gap_start = 0.0;
  const FaultRun run = RunDemoWithFaults(false, Mode::kRaslam, [&](const Frame& frame) {
    if (frame.index == 0) gap_start = frame.time_seconds + 60.0;
    return frame.time_seconds > gap_start && frame.time_seconds < gap_start + 30.0;
  });
  EXPECT_EQ(run.summary.faults.time_gaps, 1u);
  const double local = LocalErrorMeters(run, 1.0);
  std::printf("  local error %.4f m\n", local);
  EXPECT_LE(local, kSlack * LocalErrorMeters(Unbroken(false), 1.0));
}

// The odometry frame jumps by 3.6 m and 1 rad between two scans (a reset, or the odometry
// kidnapped) and stays moved: one increment is rejected, the ones after it are fine.
// Measured: relation error 0.0033 m, max position error 0.045 m (unbroken: 0.0034 / 0.045 m).
TEST(Faults, OdometryJump) {
  const Pose2 moved(3.0, -2.0, 1.0);
  const FaultRun run = RunDemoWithFaults(true, Mode::kRaslam, {}, [&](Frame& frame) {
    if (frame.index >= 400 && frame.odom_from_robot) frame.odom_from_robot = moved * *frame.odom_from_robot;
  });
  EXPECT_EQ(run.summary.faults.odometry_jumps, 1u);
  EXPECT_LE(run.relation_error_meters, kSlack * Unbroken(true).relation_error_meters);
  EXPECT_LE(run.max_position_error_meters, kSlack * Unbroken(true).max_position_error_meters);
}

// A one-frame spike: the reading jumps far away and comes back. Both increments are rejected.
TEST(Faults, OdometrySpike) {
  const FaultRun run = RunDemoWithFaults(true, Mode::kRaslam, {}, [&](Frame& frame) {
    if (frame.index == 300 && frame.odom_from_robot) frame.odom_from_robot = Pose2(50.0, 50.0, 2.0);
  });
  EXPECT_EQ(run.summary.faults.odometry_jumps, 2u);
  EXPECT_LE(run.relation_error_meters, kSlack * Unbroken(true).relation_error_meters);
  EXPECT_LE(run.max_position_error_meters, kSlack * Unbroken(true).max_position_error_meters);
}

void Blind(Frame& frame, std::size_t first, std::size_t count) {
  if (frame.index >= first && frame.index < first + count)
    std::fill(frame.scan.ranges_meters.begin(), frame.scan.ranges_meters.end(),
              static_cast<float>(frame.scan.no_return_range_meters));
}

// The laser blinded, every beam a no-return. No match and no map update (its no-returns would
// clear the walls around the robot); the prediction carries the pose. With odometry for 60
// scans (12 s, a corner included); without, for 10 scans (2 s) on a straight leg: constant
// velocity cannot follow a turn it does not see, and a longer blind stretch through a corner
// needs relocalization. Measured: relation error 0.0043 / 0.0044 m, max position error 0.198 /
// 0.148 m with / without odometry.
TEST(Faults, ScansOfOnlyNoReturns) {
  for (const bool with_odometry : {true, false}) {
    const std::size_t count = with_odometry ? 60 : 10;
    const FaultRun run =
        RunDemoWithFaults(with_odometry, Mode::kRaslam, {}, [&](Frame& frame) { Blind(frame, 200, count); });
    SCOPED_TRACE(OdometryName(with_odometry));
    EXPECT_EQ(run.summary.faults.scans_without_returns, count);
    EXPECT_GE(run.summary.failed_matches, count);
    EXPECT_LE(run.relation_error_meters, kSlack * (with_odometry ? 0.0043 : 0.0044));
    EXPECT_LE(run.max_position_error_meters, kSlack * (with_odometry ? 0.198 : 0.148));
  }
}

// Every odometry reading NaN: ignored, and the run is exactly the one without odometry.
TEST(Faults, AllNanOdometry) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const FaultRun run =
      RunDemoWithFaults(true, Mode::kRaslam, {}, [&](Frame& frame) { frame.odom_from_robot = Pose2(nan, nan, nan); });
  EXPECT_EQ(run.summary.faults.non_finite_odometry, run.summary.frames);
  EXPECT_EQ(run.summary.frames_with_odometry, 0u);
  EXPECT_EQ(run.relation_error_meters, Unbroken(false).relation_error_meters);
  EXPECT_EQ(run.max_position_error_meters, Unbroken(false).max_position_error_meters);
}

// A 40 m corridor of two bare walls 2.4 m apart, seen by a laser of 8 m range: in its middle no
// scan sees anything that fixes the position along it. Rooms at both ends.
sim::World CorridorWorld() {
  sim::World world;
  auto wall = [&](double x0, double y0, double x1, double y1) {
    world.walls.push_back({Eigen::Vector2d(x0, y0), Eigen::Vector2d(x1, y1)});
  };
  // Room A (x -6..0), the corridor (x 0..40, y -1.2..1.2), room B (x 40..46).
  wall(-6.0, -4.0, 0.0, -4.0), wall(-6.0, 4.0, 0.0, 4.0), wall(-6.0, -4.0, -6.0, 4.0);
  wall(0.0, -4.0, 0.0, -1.2), wall(0.0, 1.2, 0.0, 4.0);
  wall(0.0, -1.2, 40.0, -1.2), wall(0.0, 1.2, 40.0, 1.2);
  wall(40.0, -4.0, 40.0, -1.2), wall(40.0, 1.2, 40.0, 4.0);
  wall(40.0, -4.0, 46.0, -4.0), wall(40.0, 4.0, 46.0, 4.0), wall(46.0, -4.0, 46.0, 4.0);
  world.pillars.push_back({Eigen::Vector2d(-4.0, 2.0), 0.3});
  world.pillars.push_back({Eigen::Vector2d(44.0, -2.0), 0.3});
  return world;
}

// Along a bare corridor the scan fixes the pose across it and not along it, and the report counts
// those matches as degenerate. With odometry the odometry carries the motion along it, and the
// GPF keeps the registered pose along the axis (ScanMatchOptions::hold_degenerate_axis): measured
// 0.086 m off at most (3.96 m short at the end, 10 % of the corridor, when the grid term pulled
// back at the ends of the mapped walls; mode icp, without the grid term: 0.275 m). Without odometry the motion
// along it is not observable: the constant-velocity prediction decays and the robot seems to
// stop (measured 35.8 m off at the end, a known limit in docs/faults.md).
TEST(Faults, FortyMetreFeaturelessCorridor) {
  const std::vector<Eigen::Vector2d> path = {{-3.0, 0.0}, {43.0, 0.0}, {43.0, 2.0}};
  for (const bool with_odometry : {true, false}) {
    sim::SimulatorOptions sim_options;
    sim_options.with_odometry = with_odometry;
    sim_options.laser.max_range_meters = 8.0;
    const FaultRun run = RunWithFaults(CorridorWorld(), path, sim_options, Mode::kRaslam, {}, {});
    SCOPED_TRACE(OdometryName(with_odometry));
    // Measured 314 of 412 frames with odometry; 12 without, where the stalled estimate keeps the
    // scan near the mapped ends of the walls, which constrain it.
    EXPECT_GE(run.summary.degenerate_matches, with_odometry ? 283u : 11u);  // 314 / 12, less 10 %
    EXPECT_LE(run.max_position_error_meters, kSlack * (with_odometry ? 0.086 : 35.825));
  }
  // Mode icp, with odometry: no grid term to pull back at the ends of the walls.
  sim::SimulatorOptions sim_options;
  sim_options.laser.max_range_meters = 8.0;
  const FaultRun icp = RunWithFaults(CorridorWorld(), path, sim_options, Mode::kIcp, {}, {});
  EXPECT_LE(icp.max_position_error_meters, kSlack * 0.275);
  // Without odometry, with IcpOptions::weak_axis_keeps_guess_anisotropy: the matcher keeps the
  // constant-velocity guess along the axis instead of pulling the scan back onto the beam pattern
  // of the submap's scans, and the robot drives on (measured 0.626 m off at most, against 35.8 m without it).
  sim_options.with_odometry = false;
  RunOptions keep_guess;
  keep_guess.scan_match.icp.weak_axis_keeps_guess_anisotropy = 10.0;
  const FaultRun kept = RunWithFaults(CorridorWorld(), path, sim_options, Mode::kRaslam, {}, {}, keep_guess);
  EXPECT_LE(kept.max_position_error_meters, kSlack * 0.626);
}

// A person walks ahead of the robot down the bare corridor, slower than the robot, so that the
// laser sees them for most of it. The scan match then fixes the motion along the axis from the
// person alone and holds the robot still with them; with odometry it is caught as something
// moving with the robot (ScanMatchOptions::odometry_disagreement_chi2) and the odometry
// carries those frames. Measured 0.233 m off at most, and 22.7 m with the check off (the
// robot held still beside the person; the corridor without the person: 0.086 m).
TEST(Faults, PersonWalkingAheadInACorridor) {
  const std::vector<Eigen::Vector2d> path = {{-3.0, 0.0}, {43.0, 0.0}, {43.0, 2.0}};
  sim::World world = CorridorWorld();
  sim::Walker person;
  person.path = {Eigen::Vector2d(2.0, 0.6), Eigen::Vector2d(39.0, 0.6)};
  person.speed_meters_per_second = 0.5;  // the robot drives at 0.6 m/s
  world.walkers.push_back(person);
  sim::SimulatorOptions sim_options;
  sim_options.laser.max_range_meters = 8.0;
  const auto max_position_error = [&](bool check_on) {
    sim::Simulator simulator(world, path, sim_options);
    FaultySource source(simulator, {}, {});
    RunOptions options;
    options.mode = Mode::kRaslam;
    if (!check_on) options.scan_match.odometry_disagreement_chi2 = 0.0;
    const RunSummary summary = pipeline::Run(source, options);
    if (check_on) {
      EXPECT_GT(summary.matches_moving_with_the_robot, 0u);
    }
    const Trajectory& truth = source.truth();
    double worst = 0.0;
    for (std::size_t i = 0; i < truth.size(); ++i) {
      const Pose2 estimate = truth.front().pose * summary.laser_trajectory[i].pose;
      worst = std::max(worst, (estimate.translation() - truth[i].pose.translation()).norm());
    }
    std::printf("  moving-object check %s: max position error %.3f m, %zu matches moving with the robot\n",
                check_on ? "on" : "off", worst, summary.matches_moving_with_the_robot);
    return worst;
  };
  const double on = max_position_error(true), off = max_position_error(false);
  EXPECT_LE(on, kSlack * 0.233);
  EXPECT_GT(off, 2.0 * on);
}

}  // namespace
}  // namespace raslam::pipeline
