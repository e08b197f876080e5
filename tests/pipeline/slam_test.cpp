#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "raslam/core/errors.hpp"
#include "raslam/pipeline/outputs.hpp"
#include "raslam/pipeline/runner.hpp"
#include "raslam/pipeline/slam.hpp"
#include "raslam/sim/simulator.hpp"
#include "test_support.hpp"

namespace raslam::pipeline {
namespace {

// The simulator's demo building, recorded frame by frame (scan, stamp, mounting, odometry).
std::vector<Frame> DemoFrames(bool with_odometry) {
  sim::SimulatorOptions options;
  options.with_odometry = with_odometry;
  sim::Simulator simulator(sim::MakeDemoWorld(), sim::MakeDemoPath(), options);
  std::vector<Frame> frames;
  Frame frame;
  while (simulator.Next(frame)) frames.push_back(frame);
  return frames;
}

void ExpectSamePaths(const std::vector<Pose2>& a, const std::vector<Pose2>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].x(), b[i].x()) << "frame " << i;
    ASSERT_EQ(a[i].y(), b[i].y()) << "frame " << i;
    ASSERT_EQ(a[i].theta(), b[i].theta()) << "frame " << i;
  }
}

// A program with a laser and an odometry stream of its own gets, scan by scan, what the log
// reader's frames give: the readings at the scan stamps are taken as they are, and readings in
// between (here halfway, as the odometry's own faster rate) change nothing at the stamps.
TEST(Slam, ScansAndAnOdometryStreamGiveWhatRecordedFramesGive) {
  const std::vector<Frame> frames = DemoFrames(true);
  ASSERT_GT(frames.size(), 100u);
  RunOptions options;
  options.mode = Mode::kRaslamLc;

  Slam recorded(options);
  for (Frame frame : frames) recorded.AddFrame(frame);

  Slam pushed(options);
  pushed.SetLaserMounting(frames.front().robot_from_laser);
  std::vector<Pose2> returned;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const Frame& f = frames[i];
    ASSERT_TRUE(f.odom_from_robot);
    pushed.AddOdometry(f.time_seconds, *f.odom_from_robot);
    returned.push_back(pushed.AddScan(f.scan, f.time_seconds).mean);
    if (i + 1 < frames.size()) {
      // A reading halfway to the next scan, on the straight line between the two.
      const Frame& next = frames[i + 1];
      const Pose2 a = *f.odom_from_robot, b = *next.odom_from_robot;
      const Eigen::Vector2d middle = 0.5 * (a.translation() + b.translation());
      pushed.AddOdometry(0.5 * (f.time_seconds + next.time_seconds),
                         Pose2(middle.x(), middle.y(), a.theta() + 0.5 * NormalizeAngle(b.theta() - a.theta())));
    }
  }
  EXPECT_EQ(pushed.frames(), frames.size());
  ExpectSamePaths(pushed.RobotPath(), recorded.RobotPath());
  ASSERT_TRUE(pushed.Graph());
  EXPECT_GT(pushed.Graph()->loop_edges().size(), 0u);
  // AddScan returned each pose as it was estimated then; the path after loop closure differs.
  EXPECT_EQ(returned.back().x(), recorded.SummarySoFar().robot_path.back().x());
}

// pipeline::Run is a loop over the source that calls AddFrame: the same summary.
TEST(Slam, RunIsALoopOverAddFrame) {
  const std::vector<Frame> frames = DemoFrames(false);
  RunOptions options;
  options.mode = Mode::kRaslam;
  sim::SimulatorOptions sim_options;
  sim_options.with_odometry = false;
  sim::Simulator simulator(sim::MakeDemoWorld(), sim::MakeDemoPath(), sim_options);
  std::size_t progress_calls = 0;
  const RunSummary run = pipeline::Run(simulator, options, [&](const Frame&, const RunSummary&) { ++progress_calls; });
  Slam slam(options);
  for (Frame frame : frames) slam.AddFrame(frame);
  const RunSummary pushed = slam.Summary();
  EXPECT_EQ(progress_calls, frames.size());
  EXPECT_EQ(pushed.frames, run.frames);
  EXPECT_EQ(pushed.failed_matches, run.failed_matches);
  EXPECT_EQ(pushed.median_effective_sample_size, run.median_effective_sample_size);
  ExpectSamePaths(pushed.robot_path, run.robot_path);
  ASSERT_TRUE(pushed.grid);
  EXPECT_EQ(pushed.grid, slam.Map());
}

// Scans without points move the robot by the odometry alone: the pose after each shows the
// reading AddScan took at its stamp.
TEST(Slam, OdometryIsInterpolatedAtTheScanStampAndExtendedBriefly) {
  RunOptions options;
  options.mode = Mode::kIcp;
  options.grid_enabled = false;
  Slam slam(options);
  slam.AddOdometry(10.0, Pose2(5.0, 2.0, 0.0));
  slam.AddOdometry(11.0, Pose2(6.0, 2.0, 0.2));
  const LaserScan nothing;  // no beams
  const Pose2 first = slam.AddScan(nothing, 10.0).mean;
  EXPECT_NEAR(first.x(), 0.0, 1e-12);  // the map starts at the first pose
  const Pose2 quarter = slam.AddScan(nothing, 10.25).mean;
  EXPECT_NEAR(quarter.x(), 0.25, 1e-9);
  EXPECT_NEAR(quarter.y(), 0.0, 1e-9);
  EXPECT_NEAR(quarter.theta(), 0.05, 1e-9);
  // 0.2 s after the newest reading: its motion over the last second, extended by a fifth.
  const Pose2 ahead = slam.AddScan(nothing, 11.2).mean;
  const Pose2 expected = Pose2(1.0, 0.0, 0.2) * Pose2::FromVector(0.2 * Pose2(1.0, 0.0, 0.2).vector());
  EXPECT_NEAR(ahead.x(), expected.x(), 1e-9);
  EXPECT_NEAR(ahead.y(), expected.y(), 1e-9);
  EXPECT_NEAR(ahead.theta(), expected.theta(), 1e-9);
  EXPECT_EQ(slam.SummarySoFar().frames_with_odometry, 3u);
  // Further ahead than kMaxOdometryLeadSeconds the scan has no odometry.
  slam.AddScan(nothing, 11.0 + Slam::kMaxOdometryLeadSeconds + 0.3);
  EXPECT_EQ(slam.SummarySoFar().frames_with_odometry, 3u);
  EXPECT_EQ(slam.frames(), 4u);
}

TEST(Slam, LandmarksWithoutScansNeedTheGridOffAndAFeatureMap) {
  FeatureObservation trunk;
  trunk.center_robot = Eigen::Vector2d(4.0, 1.0);
  trunk.range_meters = trunk.center_robot.norm();
  trunk.covariance = 0.01 * Eigen::Matrix2d::Identity();
  RunOptions with_grid;
  with_grid.mode = Mode::kRaslam;
  Slam mapping(with_grid);
  EXPECT_THROW(mapping.AddLandmarks({trunk}, 0.0), std::invalid_argument);
  RunOptions icp;
  icp.mode = Mode::kIcp;
  icp.grid_enabled = false;
  Slam registering(icp);
  EXPECT_THROW(registering.AddLandmarks({trunk}, 0.0), std::invalid_argument);

  RunOptions trees;
  trees.mode = Mode::kRaslam;
  trees.grid_enabled = false;
  Slam slam(trees);
  slam.AddOdometry(0.0, Pose2());
  slam.AddOdometry(1.0, Pose2(1.0, 0.0, 0.0));
  slam.AddLandmarks({trunk}, 0.0);
  trunk.center_robot = Eigen::Vector2d(3.0, 1.0);
  const Pose2 moved = slam.AddLandmarks({trunk}, 1.0).mean;
  EXPECT_NEAR(moved.x(), 1.0, 0.1);
  ASSERT_TRUE(slam.Landmarks());
  EXPECT_FALSE(slam.Map());
}

// A stage that records what the frames looked like when it ran.
class Recorder : public Stage {
 public:
  explicit Recorder(std::string name) : Stage(std::move(name)) {}
  std::size_t frames = 0, with_points = 0, with_motion = 0, corrected = 0;

 protected:
  void ProcessFrame(Frame& frame) override {
    ++frames;
    if (!frame.points_robot.empty()) ++with_points;
    if (frame.motion_source != MotionSource::kNone) ++with_motion;
    if (frame.correction.attempted) ++corrected;
  }
};

// A term that says nothing (the same value for every pose) and counts how often it is asked.
class CountingTerm : public gpf::LikelihoodTerm {
 public:
  mutable std::size_t calls = 0;
  std::string name() const override { return "counting"; }

 protected:
  double ComputeLogLikelihood(const Pose2&) const override {
    ++calls;
    return 0.0;
  }
};

TEST(Slam, PluginStagesRunAtTheirPointsAndTermsInTheFilter) {
  std::vector<Frame> frames = DemoFrames(true);
  frames.resize(100);
  RunOptions options;
  options.mode = Mode::kRaslamLc;
  Plugins plugins;
  auto first = std::make_unique<Recorder>("mine_after_preprocessing");
  auto second = std::make_unique<Recorder>("mine_after_localization");
  auto third = std::make_unique<Recorder>("mine_after_mapping");
  Recorder *after_preprocessing = first.get(), *after_localization = second.get(), *after_mapping = third.get();
  plugins.stages.emplace_back(StagePoint::kAfterMapping, std::move(third));
  plugins.stages.emplace_back(StagePoint::kAfterPreprocessing, std::move(first));
  plugins.stages.emplace_back(StagePoint::kAfterLocalization, std::move(second));
  auto term = std::make_shared<CountingTerm>();
  plugins.likelihood_terms.push_back(term);
  Slam slam(options, std::move(plugins));
  for (Frame& frame : frames) slam.AddFrame(frame);

  EXPECT_EQ(after_preprocessing->frames, frames.size());
  EXPECT_EQ(after_preprocessing->with_points, frames.size());
  EXPECT_EQ(after_preprocessing->with_motion, 0u);                // nothing estimated yet
  EXPECT_EQ(after_localization->with_motion, frames.size() - 1);  // the first frame is the origin
  EXPECT_EQ(after_localization->corrected, frames.size() - 1);    // the filter ran before it
  EXPECT_EQ(after_mapping->frames, frames.size());
  EXPECT_GT(term->calls, 0u);
  std::vector<std::string> names;
  for (const StageTiming& t : slam.Summary().timings) names.push_back(t.name);
  const auto at = [&](const std::string& name) { return std::find(names.begin(), names.end(), name) - names.begin(); };
  EXPECT_EQ(at("mine_after_preprocessing"), at("preprocess") + 1);
  EXPECT_GT(at("mine_after_localization"), at("gpf"));
  EXPECT_LT(at("mine_after_localization"), at("grid_update"));
  EXPECT_EQ(at("mine_after_mapping"), static_cast<std::ptrdiff_t>(names.size()) - 1);
  EXPECT_GT(at("mine_after_mapping"), at("loop_closure"));
}

TEST(Slam, LikelihoodTermsNeedTheParticleFilter) {
  RunOptions options;
  options.mode = Mode::kIcp;
  Plugins plugins;
  plugins.likelihood_terms.push_back(std::make_shared<CountingTerm>());
  EXPECT_THROW(Slam(options, std::move(plugins)), std::invalid_argument);
}

// Save writes what raslam run writes but its report: every file of a loop-closing run.
TEST(Slam, SaveWritesTheRunsFolder) {
  std::vector<Frame> frames = DemoFrames(true);
  frames.resize(300);
  RunOptions options;
  options.mode = Mode::kRaslamLc;
  Slam slam(options);
  for (Frame& frame : frames) slam.AddFrame(frame);
  const std::filesystem::path dir = std::filesystem::path(testing::MakeTempDir()) / "run";
  slam.Save(dir.string());
  for (const char* name :
       {"trajectory.tum", "options.yaml", "map.pgm", "map.yaml", "map.bt", "map.png", "landmarks.csv", "graph.g2o"})
    EXPECT_TRUE(std::filesystem::is_regular_file(dir / name)) << name;
  EXPECT_FALSE(std::filesystem::exists(dir / "report.json"));
  std::ifstream trajectory(dir / "trajectory.tum");
  std::size_t lines = 0;
  for (std::string line; std::getline(trajectory, line);)
    if (!line.empty() && line[0] != '#') ++lines;
  EXPECT_EQ(lines, frames.size());
  // A directory that cannot be made (a file stands in its place) is an OutputError.
  const std::filesystem::path file = std::filesystem::path(testing::MakeTempDir()) / "taken";
  std::ofstream(file) << "x";
  EXPECT_THROW(slam.Save(file.string()), OutputError);
}

// A saved folder is a way to construct Slam: localizing on it gives what the same map read by
// hand gives, frame by frame; going on mapping in mode raslam takes its landmarks too; a folder
// without a map.bt is an InputError naming that file.
TEST(Slam, ConstructsFromASavedFolder) {
  std::vector<Frame> frames = DemoFrames(true);
  frames.resize(200);
  RunOptions mapping;
  mapping.mode = Mode::kRaslam;
  Slam first(mapping);
  for (Frame frame : frames) first.AddFrame(frame);
  const std::string dir = (std::filesystem::path(testing::MakeTempDir()) / "saved").string();
  first.Save(dir);

  RunOptions localizing;
  localizing.mode = Mode::kLocalize;
  localizing.start_map_from_robot = Pose2();
  Slam from_folder(localizing, dir);
  Slam from_map(localizing, ReadSavedMap(dir, localizing, false));
  for (std::size_t i = 0; i < 50; ++i) {
    Frame a = frames[i], b = frames[i];
    from_folder.AddFrame(a);
    from_map.AddFrame(b);
  }
  ExpectSamePaths(from_folder.RobotPath(), from_map.RobotPath());
  EXPECT_EQ(from_folder.Landmarks(), nullptr);

  Slam resumed(mapping, dir);
  ASSERT_NE(resumed.Landmarks(), nullptr);
  EXPECT_EQ(resumed.Landmarks()->landmarks().size(), first.Landmarks()->confirmed_count());  // the saved ones
  EXPECT_GT(resumed.Landmarks()->landmarks().size(), 0u);

  const std::string empty = testing::MakeTempDir();
  try {
    Slam missing(localizing, empty);
    FAIL() << "a folder without map.bt was accepted";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("map.bt"), std::string::npos) << error.what();
  }
}

}  // namespace
}  // namespace raslam::pipeline
