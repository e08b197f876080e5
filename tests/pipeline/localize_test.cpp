// Mode localize: a run localizes against the map an earlier run made and saved (map.bt), without
// changing it; from a given start, found globally without one, and found again after a kidnap.
// Bounds were set from measured runs with margin; the measured values are in the comments.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>

#include "raslam/eval/relation_metric.hpp"
#include "raslam/grid/map_export.hpp"
#include "raslam/io/carmen_reader.hpp"
#include "raslam/io/trajectory_io.hpp"
#include "raslam/pipeline/runner.hpp"
#include "raslam/sim/simulator.hpp"
#include "test_support.hpp"

namespace raslam::pipeline {
namespace {

/// The map as a later run gets it: written to map.bt and read back.
PriorMap SaveAndLoad(const grid::OccupancyGrid& grid) {
  const std::string path = testing::MakeTempDir() + "/map.bt";
  grid::WriteBt(grid, path);
  return PriorMap{std::make_shared<grid::OccupancyGrid>(grid::ReadBt(path)), nullptr};
}

/// Passes the frames of `source` on, leaving out those `skip` says, renumbered; keeps the
/// simulator's truth of the frames passed when there is one.
class SkippingSource : public FrameSource {
 public:
  SkippingSource(FrameSource& source, std::function<bool(std::size_t)> skip, const sim::Simulator* simulator = nullptr)
      : source_(source), skip_(std::move(skip)), simulator_(simulator) {}
  bool Next(Frame& frame) override {
    while (source_.Next(frame)) {
      if (skip_(read_++)) continue;
      if (simulator_) truth_.push_back(simulator_->ground_truth().back());
      frame.index = emitted_++;
      return true;
    }
    return false;
  }
  const Trajectory& truth() const { return truth_; }

 private:
  FrameSource& source_;
  std::function<bool(std::size_t)> skip_;
  const sim::Simulator* simulator_;
  std::size_t read_ = 0, emitted_ = 0;
  Trajectory truth_;
};

struct SimMap {
  PriorMap map;
  Pose2 world_from_map;  ///< the mapping run's first pose: its map frame in the world
};

/// The demo building mapped by mode raslam with odometry, saved and read back.
const SimMap& DemoMap() {
  static const SimMap mapped = [] {
    sim::Simulator simulator(sim::MakeDemoWorld(), sim::MakeDemoPath());
    RunOptions options;
    options.mode = Mode::kRaslam;
    const RunSummary summary = pipeline::Run(simulator, options);
    return SimMap{SaveAndLoad(*summary.grid), simulator.ground_truth().front().pose};
  }();
  return mapped;
}

struct LocalizeRun {
  RunSummary summary;
  std::vector<double> errors_meters;  ///< per frame, position against the truth in the map frame
};

/// Localizes a second simulated run (other noise) through the demo building.
LocalizeRun LocalizeDemo(bool with_odometry, std::optional<Pose2> start, std::function<bool(std::size_t)> skip) {
  sim::SimulatorOptions sim_options;
  sim_options.with_odometry = with_odometry;
  sim_options.seed = 7;
  sim::Simulator simulator(sim::MakeDemoWorld(), sim::MakeDemoPath(), sim_options);
  SkippingSource source(simulator, std::move(skip), &simulator);
  RunOptions options;
  options.mode = Mode::kLocalize;
  options.start_map_from_robot = start;
  LocalizeRun run;
  run.summary = pipeline::Run(source, options, {}, &DemoMap().map);
  const Pose2 map_from_world = DemoMap().world_from_map.inverse();
  for (std::size_t i = 0; i < source.truth().size(); ++i) {
    const Pose2 truth = map_from_world * source.truth()[i].pose;
    run.errors_meters.push_back((run.summary.laser_trajectory[i].pose.translation() - truth.translation()).norm());
  }
  const LocalizationSummary& l = run.summary.localization;
  std::printf("  %zu frames: %zu tracked, %zu lost, %zu searches, median agreement %.2f, events:", run.summary.frames,
              l.frames_tracking, l.frames_lost, l.searches, l.median_map_agreement);
  for (const LocalizationEvent& e : l.events)
    std::printf(" %s@%zu", e.kind == LocalizationEvent::Kind::kLost ? "lost" : "found", e.frame_index);
  std::printf("\n");
  return run;
}

double MaxFrom(const std::vector<double>& values, std::size_t first) {
  double m = 0.0;
  for (std::size_t i = first; i < values.size(); ++i) m = std::max(m, values[i]);
  return m;
}

TEST(Localize, NeedsAMap) {
  RunOptions options;
  options.mode = Mode::kLocalize;
  EXPECT_THROW(MakePipeline(options), std::invalid_argument);
  EXPECT_EQ(ParseMode("localize"), Mode::kLocalize);
  EXPECT_EQ(ToString(Mode::kLocalize), "localize");
}

TEST(Localize, FromAGivenStartTracksTheWholeRunAndLeavesTheMapAlone) {
  const std::size_t occupied = DemoMap().map.grid->occupied_cells();
  for (const bool with_odometry : {true, false}) {
    SCOPED_TRACE(with_odometry ? "with odometry" : "without odometry");
    const LocalizeRun run = LocalizeDemo(with_odometry, Pose2(), [](std::size_t) { return false; });
    const double max_error = MaxFrom(run.errors_meters, 0);
    std::printf("  max position error %.3f m\n", max_error);
    EXPECT_EQ(run.summary.localization.frames_lost, 0u);
    EXPECT_TRUE(run.summary.localization.events.empty());
    EXPECT_LT(max_error, 0.15);
    EXPECT_GT(run.summary.localization.median_map_agreement, 0.8);
  }
  EXPECT_EQ(DemoMap().map.grid->occupied_cells(), occupied);
}

TEST(Localize, WithoutAStartFindsItselfAndThenTracks) {
  // Starts a third of the way along the path, where the map frame's origin is far away.
  const LocalizeRun run = LocalizeDemo(true, std::nullopt, [](std::size_t i) { return i < 150; });
  const auto& events = run.summary.localization.events;
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.front().kind, LocalizationEvent::Kind::kFound);
  EXPECT_LT(events.front().frame_index, 40u);
  const double max_error = MaxFrom(run.errors_meters, events.front().frame_index);
  std::printf("  found at frame %zu; max position error after it %.3f m\n", events.front().frame_index, max_error);
  EXPECT_LT(max_error, 0.15);
  EXPECT_EQ(events.size(), 1u);
}

TEST(Localize, AKidnappedRobotIsLostThenFoundAgain) {
  // Without odometry, 60 frames (12 s, about 7 m of path) vanish: the robot reappears elsewhere.
  const std::size_t kidnap = 200;
  const LocalizeRun run = LocalizeDemo(false, Pose2(), [&](std::size_t i) { return i >= kidnap && i < kidnap + 60; });
  const auto& events = run.summary.localization.events;
  ASSERT_GE(events.size(), 2u);
  EXPECT_EQ(events[0].kind, LocalizationEvent::Kind::kLost);
  EXPECT_GE(events[0].frame_index, kidnap);
  EXPECT_EQ(events.back().kind, LocalizationEvent::Kind::kFound);
  const double before = MaxFrom(std::vector<double>(run.errors_meters.begin(), run.errors_meters.begin() + kidnap), 0);
  const double after = MaxFrom(run.errors_meters, events.back().frame_index);
  std::printf("  lost at frame %zu, found at %zu; max error before the kidnap %.3f m, after the fix %.3f m\n",
              events[0].frame_index, events.back().frame_index, before, after);
  EXPECT_LT(before, 0.15);
  EXPECT_LT(after, 0.15);
  EXPECT_LT(events.back().frame_index - events[0].frame_index, 60u);
}

// Multi-session mapping: a second session starts somewhere in the first one's saved map, finds
// itself, and goes on mapping; the map grows where only the second session went.
TEST(Resume, ASecondSessionFindsItselfInTheSavedMapAndExtendsIt) {
  std::size_t total = 0;
  {
    sim::Simulator counter(sim::MakeDemoWorld(), sim::MakeDemoPath());
    Frame frame;
    while (counter.Next(frame)) ++total;
  }
  const std::size_t cut = total / 2;
  sim::Simulator first(sim::MakeDemoWorld(), sim::MakeDemoPath());
  SkippingSource head(first, [&](std::size_t i) { return i >= cut; }, &first);
  RunOptions options;
  options.mode = Mode::kRaslam;
  const RunSummary session1 = pipeline::Run(head, options);
  const Pose2 map_from_world = first.ground_truth().front().pose.inverse();
  PriorMap map = SaveAndLoad(*session1.grid);
  const std::size_t occupied_before = map.grid->occupied_cells();

  sim::SimulatorOptions sim_options;
  sim_options.seed = 7;
  sim::Simulator second(sim::MakeDemoWorld(), sim::MakeDemoPath(), sim_options);
  SkippingSource tail(second, [&](std::size_t i) { return i + 30 < cut; }, &second);  // 30 scans of overlap
  const RunSummary session2 = pipeline::Run(tail, options, {}, &map);
  const auto& events = session2.localization.events;
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.front().kind, LocalizationEvent::Kind::kFound);
  double max_error = 0.0;
  for (std::size_t i = events.front().frame_index; i < tail.truth().size(); ++i) {
    const Pose2 truth = map_from_world * tail.truth()[i].pose;
    max_error = std::max(max_error, (session2.laser_trajectory[i].pose.translation() - truth.translation()).norm());
  }
  std::printf("  session 1: %zu scans, %zu occupied cells; session 2: %zu scans, found at %zu, max error after %.3f m, "
              "%zu occupied cells now\n",
              session1.frames, occupied_before, session2.frames, events.front().frame_index, max_error,
              map.grid->occupied_cells());
  EXPECT_LT(events.front().frame_index, 30u);
  EXPECT_LT(max_error, 0.3);
  EXPECT_GT(map.grid->occupied_cells(), occupied_before + occupied_before / 10);
  EXPECT_EQ(session2.grid, map.grid);
}

TEST(Resume, RaslamLcCannotResume) {
  RunOptions options;
  options.mode = Mode::kRaslamLc;
  PriorMap map{std::make_shared<grid::OccupancyGrid>(), nullptr};
  EXPECT_THROW(MakePipeline(options, &map), std::invalid_argument);
}

// Issue 7's goal: ACES localized on the map raslam+lc made from the same log, at or below
// 0.060 m; and found from an unknown start halfway through the log.
TEST(AcesLocalize, OnTheRaslamLcMapFromAStartAndWithout) {
  std::string log, relations_path;
  RASLAM_REQUIRE_DATA("aces/aces.clf.gz", log);
  RASLAM_REQUIRE_DATA("aces/aces.relations", relations_path);
  const auto relations = io::ReadRelations(relations_path);
  RunOptions mapping;
  mapping.mode = Mode::kRaslamLc;
  io::CarmenReader mapping_reader(log);
  const RunSummary mapped = pipeline::Run(mapping_reader, mapping);
  const PriorMap map = SaveAndLoad(*mapped.grid);

  RunOptions options;
  options.mode = Mode::kLocalize;
  options.start_map_from_robot = Pose2();
  io::CarmenReader reader(log);
  const RunSummary tracked = pipeline::Run(reader, options, {}, &map);
  const eval::RelationErrors errors = eval::EvaluateRelations(relations, tracked.laser_trajectory);
  std::printf("  from the start: relation error %.4f m, %zu frames lost, %.1fx real time\n",
              errors.translation_meters.mean, tracked.localization.frames_lost,
              tracked.log_duration_seconds / tracked.wall_seconds);
  EXPECT_EQ(errors.relations_used, 1279u);
  EXPECT_LT(errors.translation_meters.mean, 0.060);
  EXPECT_EQ(tracked.localization.frames_lost, 0u);

  // Halfway through, with no start: the pose must be found, and then agree with the map's own
  // trajectory of the same scans.
  const std::size_t half = mapped.laser_trajectory.size() / 2;
  options.start_map_from_robot.reset();
  io::CarmenReader second_reader(log);
  SkippingSource second_half(second_reader, [&](std::size_t i) { return i < half; });
  const RunSummary found = pipeline::Run(second_half, options, {}, &map);
  const auto& events = found.localization.events;
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.front().kind, LocalizationEvent::Kind::kFound);
  std::size_t far = 0;
  for (std::size_t i = events.front().frame_index; i < found.laser_trajectory.size(); ++i) {
    const Pose2 error = Between(mapped.laser_trajectory[half + i].pose, found.laser_trajectory[i].pose);
    far += error.translation().norm() > 0.2;
  }
  std::printf("  from halfway without a start: found after %zu scans (%.1f s), %zu events, %zu of %zu later scans "
              "more than 0.2 m from the mapping trajectory\n",
              events.front().frame_index, events.front().time_seconds - found.laser_trajectory.front().time_seconds,
              events.size(), far, found.laser_trajectory.size() - events.front().frame_index);
  EXPECT_LT(events.front().frame_index, 100u);
  EXPECT_LT(far, (found.laser_trajectory.size() - events.front().frame_index) / 50);
}

}  // namespace
}  // namespace raslam::pipeline
