#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <vector>

#include "raslam/core/errors.hpp"
#include "raslam/eval/relation_metric.hpp"
#include "raslam/pipeline/config.hpp"
#include "raslam/pipeline/runner.hpp"
#include "raslam/pipeline/stages.hpp"
#include "raslam/registration/local_submap.hpp"
#include "raslam/sim/simulator.hpp"
#include "test_support.hpp"

namespace raslam::pipeline {
namespace {

using ::raslam::testing::ReadText;
using ::raslam::testing::WriteText;

// Dead reckoning: the odometry poses of the frames, as a trajectory to score.
struct SimulatedRun {
  RunSummary summary;
  Trajectory truth;
  Trajectory odometry;
};

RunOptions IcpOptions() {
  RunOptions options;
  options.mode = Mode::kIcp;
  return options;
}

SimulatedRun RunDemo(bool with_odometry, const RunOptions& options) {
  sim::SimulatorOptions sim_options;
  sim_options.with_odometry = with_odometry;
  sim::Simulator simulator(sim::MakeDemoWorld(), sim::MakeDemoPath(), sim_options);
  SimulatedRun run;
  run.summary = pipeline::Run(simulator, options, [&](const Frame& frame, const RunSummary&) {
    if (frame.odom_from_robot) run.odometry.push_back({frame.timestamp, frame.time_seconds, *frame.odom_from_robot});
  });
  run.truth = simulator.ground_truth();
  return run;
}

TEST(IcpMode, OnTheSimulatorBeatsOdometryAndStaysAccurate) {
  const SimulatedRun run = RunDemo(true, IcpOptions());
  const auto relations = sim::RelationsFromTruth(run.truth);
  const auto icp = eval::EvaluateRelations(relations, run.summary.laser_trajectory);
  const auto odometry = eval::EvaluateRelations(relations, run.odometry);
  ASSERT_EQ(icp.relations_missing, 0u);
  ASSERT_GT(icp.relations_used, 100u);
  EXPECT_LT(icp.translation_meters.mean, 0.5 * odometry.translation_meters.mean)
      << "icp " << icp.translation_meters.mean << " m, odometry " << odometry.translation_meters.mean << " m";
  EXPECT_LT(icp.translation_meters.mean, 0.03);
  EXPECT_EQ(run.summary.failed_matches, 0u);
}

TEST(IcpMode, OnTheSimulatorWorksWithoutOdometry) {
  const SimulatedRun run = RunDemo(false, IcpOptions());
  EXPECT_TRUE(run.odometry.empty());
  const auto icp = eval::EvaluateRelations(sim::RelationsFromTruth(run.truth), run.summary.laser_trajectory);
  EXPECT_LT(icp.translation_meters.mean, 0.05);
}

TEST(IcpMode, SameInputSameTrajectory) {
  const SimulatedRun a = RunDemo(true, IcpOptions()), b = RunDemo(true, IcpOptions());
  ASSERT_EQ(a.summary.laser_trajectory.size(), b.summary.laser_trajectory.size());
  for (std::size_t i = 0; i < a.summary.laser_trajectory.size(); ++i) {
    ASSERT_EQ(a.summary.laser_trajectory[i].pose.x(), b.summary.laser_trajectory[i].pose.x()) << i;
    ASSERT_EQ(a.summary.laser_trajectory[i].pose.theta(), b.summary.laser_trajectory[i].pose.theta()) << i;
  }
}

// The grid modes on the simulator: they build a map and stay close to the truth.
TEST(GridModes, OnTheSimulatorBuildAMapAndStayBounded) {
  for (const Mode mode : {Mode::kIcpGrid, Mode::kRaslam}) {
    RunOptions options;
    options.mode = mode;
    const SimulatedRun run = RunDemo(true, options);
    const auto errors = eval::EvaluateRelations(sim::RelationsFromTruth(run.truth), run.summary.laser_trajectory);
    EXPECT_LT(errors.translation_meters.mean, 0.05) << ToString(mode);
    ASSERT_TRUE(run.summary.grid) << ToString(mode);
    // The first pose is the origin of the map; the robot starts in free space.
    EXPECT_EQ(run.summary.grid->At(Eigen::Vector2d(0.0, 0.0)), grid::Occupancy::kFree) << ToString(mode);
    EXPECT_EQ(run.summary.corrections_attempted, run.summary.frames - 1) << ToString(mode);
  }
}

// Issue 3: on the same simulated run, the full filter is more accurate than registration alone,
// with and without odometry.
TEST(GridModes, RaslamBeatsIcpOnTheSameSimulatedRun) {
  for (const bool with_odometry : {true, false}) {
    const RunOptions icp_options = IcpOptions();
    RunOptions raslam_options;
    raslam_options.mode = Mode::kRaslam;
    const SimulatedRun icp = RunDemo(with_odometry, icp_options);
    const SimulatedRun raslam = RunDemo(with_odometry, raslam_options);
    const auto relations = sim::RelationsFromTruth(icp.truth);
    const double icp_error = eval::EvaluateRelations(relations, icp.summary.laser_trajectory).translation_meters.mean;
    const double raslam_error =
        eval::EvaluateRelations(relations, raslam.summary.laser_trajectory).translation_meters.mean;
    EXPECT_LT(raslam_error, icp_error) << (with_odometry ? "with" : "without") << " odometry";
    // The proposal covers the posterior: the weights stay nearly even.
    EXPECT_GT(raslam.summary.median_effective_sample_size, 0.5 * RunOptions{}.localization.filter.sample_count);
  }
}

// The simulated building is static: the moving-object filter must find (almost) nothing there,
// and the run stays as accurate.
TEST(GridModes, MovingObjectFilterDropsAlmostNothingInAStaticWorld) {
  RunOptions options;
  options.mode = Mode::kRaslam;
  options.moving_objects.enabled = true;
  const SimulatedRun run = RunDemo(true, options);
  std::size_t beams = 0;
  sim::Simulator simulator(sim::MakeDemoWorld(), sim::MakeDemoPath());
  for (Frame frame; simulator.Next(frame);) beams += frame.scan.ranges_meters.size();
  EXPECT_LT(run.summary.moving_object_points, beams / 1000);
  const auto errors = eval::EvaluateRelations(sim::RelationsFromTruth(run.truth), run.summary.laser_trajectory);
  EXPECT_LT(errors.translation_meters.mean, 0.01);
}

TEST(GridModes, RaslamSameSeedSameTrajectory) {
  RunOptions options;
  options.mode = Mode::kRaslam;
  const SimulatedRun a = RunDemo(false, options), b = RunDemo(false, options);
  ASSERT_EQ(a.summary.laser_trajectory.size(), b.summary.laser_trajectory.size());
  for (std::size_t i = 0; i < a.summary.laser_trajectory.size(); ++i) {
    ASSERT_EQ(a.summary.laser_trajectory[i].pose.x(), b.summary.laser_trajectory[i].pose.x()) << i;
    ASSERT_EQ(a.summary.laser_trajectory[i].pose.theta(), b.summary.laser_trajectory[i].pose.theta()) << i;
  }
}

// Issue 5: mode raslam+lc on the simulated building (its path drives the corridor loop and
// comes back through the hall): loops are found and kept, every frame gets a pose from the
// graph, and the run is as accurate as raslam within 10 %.
TEST(LoopClosureMode, OnTheSimulatedBuildingClosesLoopsAndStaysAsAccurate) {
  for (const bool with_odometry : {true, false}) {
    RunOptions raslam_options, lc_options;
    raslam_options.mode = Mode::kRaslam;
    lc_options.mode = Mode::kRaslamLc;
    const SimulatedRun raslam = RunDemo(with_odometry, raslam_options);
    const SimulatedRun lc = RunDemo(with_odometry, lc_options);
    const auto relations = sim::RelationsFromTruth(lc.truth);
    const double raslam_error =
        eval::EvaluateRelations(relations, raslam.summary.laser_trajectory).translation_meters.mean;
    const double lc_error = eval::EvaluateRelations(relations, lc.summary.laser_trajectory).translation_meters.mean;
    ASSERT_TRUE(lc.summary.loop_closer);
    const loop_closure::LoopCloser& closer = *lc.summary.loop_closer;
    std::printf(
        "[ measured ] demo %s odometry: raslam %.5f m, raslam+lc %.5f m; %zu keyframes, %zu candidates, "
        "%zu loop edges kept\n",
        with_odometry ? "with" : "without", raslam_error, lc_error, closer.keyframes().size(), closer.proposed(),
        closer.loop_edges().size());
    EXPECT_GE(closer.loop_edges().size(), 10u);
    EXPECT_EQ(lc.summary.laser_trajectory.size(), lc.summary.frames);
    EXPECT_LT(lc_error, 1.1 * raslam_error) << (with_odometry ? "with" : "without") << " odometry";
    EXPECT_FALSE(raslam.summary.loop_closer);
  }
}

// Issue 17: the grid rebuilt over the frames after a loop closure, on this thread or on a worker
// thread, gives the same run either way, pose for pose and cell for cell, and as the rebuild at
// once it is as accurate as raslam within 10 %.
TEST(LoopClosureMode, RebuildOverFramesIsTheSameOnOneThreadAndOnTwo) {
  RunOptions raslam_options, at_once, on_this_thread, on_worker;
  raslam_options.mode = at_once.mode = on_this_thread.mode = on_worker.mode = Mode::kRaslamLc;
  raslam_options.mode = Mode::kRaslam;
  on_this_thread.loop_closure.rebuild_scans_per_frame = on_worker.loop_closure.rebuild_scans_per_frame = 4;
  on_worker.loop_closure.rebuild_on_worker_thread = true;
  // The demo's loops move the keyframes by millimetres: rebuild after those too.
  for (RunOptions* o : {&at_once, &on_this_thread, &on_worker}) o->loop_closure.rebuild_shift_meters = 0.002;
  const SimulatedRun raslam = RunDemo(true, raslam_options);
  const SimulatedRun one = RunDemo(true, on_this_thread);
  const SimulatedRun two = RunDemo(true, on_worker);
  const SimulatedRun now = RunDemo(true, at_once);
  ASSERT_EQ(one.summary.laser_trajectory.size(), two.summary.laser_trajectory.size());
  for (std::size_t i = 0; i < one.summary.laser_trajectory.size(); ++i) {
    const Pose2& a = one.summary.laser_trajectory[i].pose;
    const Pose2& b = two.summary.laser_trajectory[i].pose;
    ASSERT_TRUE(a.x() == b.x() && a.y() == b.y() && a.theta() == b.theta()) << "frame " << i;
  }
  ASSERT_TRUE(one.summary.grid && two.summary.grid);
  const grid::CellBox& box = one.summary.grid->known_bounds();
  ASSERT_FALSE(box.empty());
  for (int cy = box.min_cy; cy <= box.max_cy(); ++cy)
    for (int cx = box.min_cx; cx <= box.max_cx(); ++cx)
      ASSERT_EQ(one.summary.grid->LogOdds(cx, cy), two.summary.grid->LogOdds(cx, cy)) << cx << ", " << cy;
  EXPECT_GT(one.summary.loop_closure_times.map_rebuilds, 0u);
  EXPECT_EQ(one.summary.loop_closure_times.map_rebuilds, two.summary.loop_closure_times.map_rebuilds);

  const auto relations = sim::RelationsFromTruth(one.truth);
  const auto error = [&](const SimulatedRun& run) {
    return eval::EvaluateRelations(relations, run.summary.laser_trajectory).translation_meters.mean;
  };
  std::printf(
      "[ measured ] demo with odometry: raslam %.5f m, raslam+lc rebuilt at once %.5f m, over frames %.5f m "
      "(%zu rebuilds)\n",
      error(raslam), error(now), error(one), one.summary.loop_closure_times.map_rebuilds);
  EXPECT_LT(error(one), 1.1 * error(raslam));
  EXPECT_LT(error(now), 1.1 * error(raslam));
}

// Issue 4: on the simulated park (90 trunks of radius 0.1-0.5 m and two walls), raslam with
// trunks extracted from the raw scans beats it without them, with and without odometry, for
// several noise draws of the simulator. The extractor and the feature map run on raw scans
// against exact truth here.
// Under RASLAM_TEST_SCAN_LIMIT (the sanitizer run, where the park runs 13x slower) one seed.
TEST(FeatureModes, TreesFromRawScansImproveRaslamOnTheSimulatedPark) {
  std::vector<std::uint32_t> seeds = {42u, 7u, 1234u};
  if (const char* limit = std::getenv("RASLAM_TEST_SCAN_LIMIT"); limit != nullptr && *limit != '\0') seeds.resize(1);
  for (const std::uint32_t seed : seeds) {
    for (const bool with_odometry : {true, false}) {
      sim::SimulatorOptions sim_options;
      sim_options.with_odometry = with_odometry;
      sim_options.seed = seed;
      double error[2] = {0.0, 0.0};
      std::size_t landmarks = 0;
      for (const bool features : {false, true}) {
        RunOptions options;
        options.mode = Mode::kRaslam;
        options.features.enabled = features;
        sim::Simulator simulator(sim::MakeParkWorld(), sim::MakeParkPath(), sim_options);
        const RunSummary summary = pipeline::Run(simulator, options);
        const auto relations = sim::RelationsFromTruth(simulator.ground_truth());
        error[features] = eval::EvaluateRelations(relations, summary.laser_trajectory).translation_meters.mean;
        if (features) landmarks = summary.features ? summary.features->confirmed_count() : 0;
      }
      std::printf("[ measured ] park, seed %u, %s odometry: features off %.5f m, on %.5f m, %zu landmarks\n", seed,
                  with_odometry ? "with" : "without", error[0], error[1], landmarks);
      EXPECT_LT(error[1], error[0]) << "seed " << seed << (with_odometry ? " with" : " without") << " odometry";
      EXPECT_GT(landmarks, 60u) << "of the park's 90 trunks";
    }
  }
}

TEST(Config, DefaultsRoundTripThroughYaml) {
  RunOptions changed;
  changed.scan_match.icp.max_iterations = 17;
  changed.submap.max_scans = 3;
  changed.scan_match.fuse_odometry = false;
  changed.preprocess.max_range_meters = 12.5;
  changed.localization.filter.seed = 77;
  changed.localization.grid_term.point_stride = 3;
  changed.grid.resolution_meters = 0.1;
  const std::string path = WriteText("options.yaml", ToYaml(changed));
  const RunOptions read = LoadRunOptions(path);
  EXPECT_EQ(read.scan_match.icp.max_iterations, 17);
  EXPECT_EQ(read.submap.max_scans, 3u);
  EXPECT_FALSE(read.scan_match.fuse_odometry);
  EXPECT_EQ(read.preprocess.max_range_meters, 12.5);
  EXPECT_EQ(read.localization.filter.seed, 77u);
  EXPECT_EQ(read.localization.grid_term.point_stride, 3u);
  EXPECT_EQ(read.grid.resolution_meters, 0.1);
  EXPECT_EQ(ToYaml(read), ToYaml(changed));
}

TEST(Config, UnknownKeyIsAnErrorNamingKeyAndLine) {
  const std::string path = WriteText("bad.yaml", "scan_match:\n  icp:\n    max_iterashuns: 3\n");
  try {
    LoadRunOptions(path);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 3u);
    EXPECT_NE(e.message().find("scan_match.icp.max_iterashuns"), std::string::npos) << e.what();
  }
}

TEST(Config, WrongTypeIsAnErrorNamingKey) {
  const std::string path = WriteText("bad.yaml", "submap:\n  max_scans: many\n");
  try {
    LoadRunOptions(path);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 2u);
    EXPECT_NE(e.message().find("submap.max_scans"), std::string::npos) << e.what();
  }
}

// Found while writing fuzz/config_fuzzer.cpp: yaml-cpp's conversion error escaped for a key that
// is a sequence or a mapping.
TEST(Config, KeyThatIsNotANameIsAnErrorNamingTheLine) {
  const std::string path = WriteText("bad.yaml", "submap:\n  ? [max_scans, 3]\n  : 4\n");
  try {
    LoadRunOptions(path);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 2u);
    EXPECT_NE(e.message().find("not an option name"), std::string::npos) << e.what();
  }
}

// Found by the same harness's read-back check: ToYaml wrote infinity and NaN as "inf" and "nan",
// which YAML reads as strings.
TEST(Config, NonFiniteValuesRoundTripThroughYaml) {
  RunOptions changed;
  changed.preprocess.max_range_meters = std::numeric_limits<double>::infinity();
  changed.preprocess.min_range_meters = -std::numeric_limits<double>::infinity();
  changed.scan_match.gap_seconds = std::numeric_limits<double>::quiet_NaN();
  const RunOptions read = LoadRunOptions(WriteText("options.yaml", ToYaml(changed)));
  EXPECT_EQ(read.preprocess.max_range_meters, std::numeric_limits<double>::infinity());
  EXPECT_EQ(read.preprocess.min_range_meters, -std::numeric_limits<double>::infinity());
  EXPECT_TRUE(std::isnan(read.scan_match.gap_seconds));
}

TEST(Config, OutOfRangeValueIsRejectedByTheComponentNamingTheField) {
  const std::string path = WriteText("bad.yaml", "scan_match:\n  icp:\n    min_inlier_fraction: 2.0\n");
  const RunOptions options = LoadRunOptions(path);
  try {
    MakePipeline(options);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("min_inlier_fraction"), std::string::npos) << e.what();
  }
}

TEST(Mode, ParsesKnownAndRejectsUnknown) {
  EXPECT_EQ(ParseMode("icp"), Mode::kIcp);
  EXPECT_EQ(ParseMode("icp+grid"), Mode::kIcpGrid);
  EXPECT_EQ(ParseMode("raslam"), Mode::kRaslam);
  EXPECT_EQ(ParseMode("raslam+lc"), Mode::kRaslamLc);
  for (const Mode mode : {Mode::kIcp, Mode::kIcpGrid, Mode::kRaslam, Mode::kRaslamLc})
    EXPECT_EQ(ParseMode(ToString(mode)), mode);
  EXPECT_THROW(ParseMode("gmapping"), std::invalid_argument);
}

// The end-to-end runs of the real logs (ACES in every mode, Victoria Park) are in
// tests/tools/published_figures_test.cpp, held to the published figures.

}  // namespace
}  // namespace raslam::pipeline
