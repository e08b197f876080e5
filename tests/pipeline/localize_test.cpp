// Mode localize: a run localizes against the map an earlier run made and saved (map.bt), without
// changing it; from a given start, found globally without one, and found again after a kidnap.
// The bounds are the measured errors against the exact truth plus 10 % (kSlack); a pose is found
// at the earliest the global localizer can accept one (after min_frames scans).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>

#include "raslam/map_io/octomap_bt.hpp"
#include "raslam/pipeline/runner.hpp"
#include "raslam/relocalization/global_localizer.hpp"
#include "raslam/sim/simulator.hpp"
#include "test_support.hpp"

namespace raslam::pipeline {
namespace {

/// The map as a later run gets it: written to map.bt and read back.
PriorMap SaveAndLoad(const grid::OccupancyGrid& grid) {
  const std::string path = testing::MakeTempDir() + "/map.bt";
  map_io::WriteBt(grid, path);
  return PriorMap{std::make_shared<grid::OccupancyGrid>(map_io::ReadBt(path)), nullptr};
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

constexpr double kSlack = 1.10;  ///< over a measured error

/// The frame index of the earliest possible fix: the first min_frames frames are all needed.
std::size_t EarliestFix() { return relocalization::GlobalLocalizerOptions{}.min_frames - 1; }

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

// Measured max position error: 0.053 m with odometry, 0.048 m without.
TEST(Localize, FromAGivenStartTracksTheWholeRunAndLeavesTheMapAlone) {
  const std::size_t occupied = DemoMap().map.grid->occupied_cells();
  for (const bool with_odometry : {true, false}) {
    SCOPED_TRACE(with_odometry ? "with odometry" : "without odometry");
    const LocalizeRun run = LocalizeDemo(with_odometry, Pose2(), [](std::size_t) { return false; });
    const double max_error = MaxFrom(run.errors_meters, 0);
    std::printf("  max position error %.3f m\n", max_error);
    EXPECT_EQ(run.summary.localization.frames_lost, 0u);
    EXPECT_TRUE(run.summary.localization.events.empty());
    EXPECT_LE(max_error, kSlack * (with_odometry ? 0.053 : 0.048));
    EXPECT_GT(run.summary.localization.median_map_agreement, 0.95);
  }
  EXPECT_EQ(DemoMap().map.grid->occupied_cells(), occupied);
}

// Measured: found at frame 9, max position error after it 0.050 m.
TEST(Localize, WithoutAStartFindsItselfAndThenTracks) {
  // Starts a third of the way along the path, where the map frame's origin is far away.
  const LocalizeRun run = LocalizeDemo(true, std::nullopt, [](std::size_t i) { return i < 150; });
  const auto& events = run.summary.localization.events;
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.front().kind, LocalizationEvent::Kind::kFound);
  EXPECT_EQ(events.front().frame_index, EarliestFix());
  const double max_error = MaxFrom(run.errors_meters, events.front().frame_index);
  std::printf("  found at frame %zu; max position error after it %.3f m\n", events.front().frame_index, max_error);
  EXPECT_LE(max_error, kSlack * 0.050);
  EXPECT_EQ(events.size(), 1u);
}

// Measured: lost at frame 225, 25 frames after the kidnap (the filter first follows the wrong map
// until its agreement stays low for 2 s), found at 234; max error 0.045 m before, 0.046 m after.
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
  EXPECT_LE(before, kSlack * 0.045);
  EXPECT_LE(after, kSlack * 0.046);
  EXPECT_LE(events[0].frame_index, kidnap + 27);  // 25 frames, plus 10 %
  EXPECT_EQ(events.back().frame_index - events[0].frame_index, EarliestFix());
}

// Multi-session mapping: a second session starts somewhere in the first one's saved map, finds
// itself, and goes on mapping; the map grows where only the second session went. Measured: found
// at 9, max error after 0.045 m, 3299 occupied cells before and 4903 after (+49 %).
TEST(Resume, ASecondSessionFindsItselfInTheSavedMapAndExtendsIt) {
  std::size_t total = 0;
  {
    sim::Simulator counter(sim::MakeDemoWorld(), sim::MakeDemoPath());
    Frame frame;
    while (counter.Next(frame)) ++total;
  }
  const std::size_t cut = total / 2;
  sim::Simulator first(sim::MakeDemoWorld(), sim::MakeDemoPath());
  SkippingSource head(
      first, [&](std::size_t i) { return i >= cut; }, &first);
  RunOptions options;
  options.mode = Mode::kRaslam;
  const RunSummary session1 = pipeline::Run(head, options);
  const Pose2 map_from_world = first.ground_truth().front().pose.inverse();
  PriorMap map = SaveAndLoad(*session1.grid);
  const std::size_t occupied_before = map.grid->occupied_cells();

  sim::SimulatorOptions sim_options;
  sim_options.seed = 7;
  sim::Simulator second(sim::MakeDemoWorld(), sim::MakeDemoPath(), sim_options);
  SkippingSource tail(
      second, [&](std::size_t i) { return i + 30 < cut; }, &second);  // 30 scans of overlap
  const RunSummary session2 = pipeline::Run(tail, options, {}, &map);
  const auto& events = session2.localization.events;
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.front().kind, LocalizationEvent::Kind::kFound);
  double max_error = 0.0;
  for (std::size_t i = events.front().frame_index; i < tail.truth().size(); ++i) {
    const Pose2 truth = map_from_world * tail.truth()[i].pose;
    max_error = std::max(max_error, (session2.laser_trajectory[i].pose.translation() - truth.translation()).norm());
  }
  std::printf(
      "  session 1: %zu scans, %zu occupied cells; session 2: %zu scans, found at %zu, max error after %.3f m, "
      "%zu occupied cells now\n",
      session1.frames, occupied_before, session2.frames, events.front().frame_index, max_error,
      map.grid->occupied_cells());
  EXPECT_EQ(events.front().frame_index, EarliestFix());
  EXPECT_LE(max_error, kSlack * 0.045);
  EXPECT_GE(static_cast<double>(map.grid->occupied_cells()), 1.49 / kSlack * static_cast<double>(occupied_before));
  EXPECT_EQ(session2.grid, map.grid);
}

TEST(Resume, RaslamLcCannotResume) {
  RunOptions options;
  options.mode = Mode::kRaslamLc;
  PriorMap map{std::make_shared<grid::OccupancyGrid>(), nullptr};
  EXPECT_THROW(MakePipeline(options, &map), std::invalid_argument);
}

// ACES localized on its own raslam+lc map, from the start and from the middle without one: in
// tests/tools/published_figures_test.cpp (PublishedFigures/AcesLocalize), held to the published figures.

}  // namespace
}  // namespace raslam::pipeline
