#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "raslam/loop_closure/loop_closer.hpp"
#include "raslam/sim/simulator.hpp"
#include "raslam/sim/world.hpp"

namespace raslam::loop_closure {
namespace {

// The scan's valid returns as points in the robot frame (the simulated laser sits at the origin).
void FillPoints(Frame& frame) {
  frame.points_robot.clear();
  const LaserScan& scan = frame.scan;
  for (std::size_t i = 0; i < scan.ranges_meters.size(); ++i) {
    const double range = scan.ranges_meters[i];
    if (!(range > 0.1) || (scan.no_return_range_meters > 0.0 && range >= scan.no_return_range_meters)) continue;
    const double angle = scan.angle_min_radians + static_cast<double>(i) * scan.angle_increment_radians;
    frame.points_robot.emplace_back(static_cast<float>(range * std::cos(angle)),
                                    static_cast<float>(range * std::sin(angle)));
  }
}

struct DriftedRun {
  std::vector<Pose2> truth;
  std::vector<Pose2> drifted;    ///< the path as a front end with a heading bias would give it
  std::vector<Pose2> corrected;  ///< the loop closer's path at the end
  std::size_t accepted = 0, proposed = 0;
};

// The simulated building's corridor loop, with the estimated path drifting by `bias_per_meter`
// radians of heading per metre driven: without loop closure it ends metres off. Each frame's
// pose is the previous (corrected) estimate composed with the true increment and the bias, as
// the pipeline would feed it.
DriftedRun RunWithDrift(double bias_per_meter, LoopCloser& closer) {
  sim::Simulator simulator(sim::MakeDemoWorld(), sim::MakeDemoPath());
  DriftedRun run;
  Pose2 estimate, uncorrected;
  Frame frame;
  while (simulator.Next(frame)) {
    const Pose2 truth = simulator.ground_truth().back().pose;
    const Pose2 step = run.truth.empty() ? Pose2() : Between(run.truth.back(), truth);
    const Pose2 biased = step * Pose2(0.0, 0.0, bias_per_meter * step.translation().norm());
    estimate = run.truth.empty() ? truth : estimate * biased;
    uncorrected = run.truth.empty() ? truth : uncorrected * biased;
    frame.increment.mean = biased;
    frame.increment.covariance = Eigen::Vector3d(2.5e-5, 2.5e-5, 4e-6).asDiagonal();
    frame.map_from_robot.mean = estimate;
    FillPoints(frame);
    const LoopClosureEvent event = closer.Update(frame);
    if (event.optimized) estimate = event.correction * estimate;
    run.truth.push_back(truth);
    run.drifted.push_back(uncorrected);
  }
  run.corrected = closer.CorrectedPath();
  run.accepted = closer.loop_edges().size();
  run.proposed = closer.proposed();
  return run;
}

double MaxError(const std::vector<Pose2>& path, const std::vector<Pose2>& truth) {
  double worst = 0.0;
  for (std::size_t i = 0; i < path.size(); ++i)
    worst = std::max(worst, (path[i].translation() - truth[i].translation()).norm());
  return worst;
}

// A long loop with drift: the loop closer recognises the start when the robot comes back,
// and the optimized path (every frame, through its keyframe) is much nearer the truth.
TEST(LoopCloser, ClosesTheSimulatedLoopAndRemovesTheDrift) {
  LoopCloser closer;
  const DriftedRun run = RunWithDrift(0.004, closer);
  ASSERT_EQ(run.corrected.size(), run.truth.size());
  const double drifted = MaxError(run.drifted, run.truth);
  const double corrected = MaxError(run.corrected, run.truth);
  std::printf(
      "[ measured ] %zu frames, %zu keyframes: loop candidates %zu, loop edges kept %zu; "
      "max error %.3f m drifted, %.3f m after loop closure\n",
      run.truth.size(), closer.keyframes().size(), run.proposed, run.accepted, drifted, corrected);
  EXPECT_GT(drifted, 1.0) << "the test needs drift to remove";
  EXPECT_GE(run.accepted, 1u);
  EXPECT_LT(corrected, 0.3 * drifted);
  EXPECT_LT(corrected, 0.5);
  // The first keyframe is the fixed origin of the graph.
  EXPECT_NEAR(run.corrected.front().x(), run.truth.front().x(), 1e-9);
}

// Without drift there is nothing to correct: loop edges agree with the path and the path stays.
TEST(LoopCloser, LeavesAnExactPathWhereItIs) {
  LoopCloser closer;
  const DriftedRun run = RunWithDrift(0.0, closer);
  EXPECT_GE(run.accepted, 1u);
  EXPECT_LT(MaxError(run.corrected, run.truth), 0.05);
}

// A false loop edge (two places 5 m apart declared the same, with a confident information)
// disagrees with the sequential chain and the true loop edges: the consistency check drops it,
// and the path does not bend.
TEST(LoopCloser, DropsAnInjectedFalseLoopEdge) {
  LoopCloser closer;
  const DriftedRun run = RunWithDrift(0.0, closer);
  ASSERT_GT(closer.keyframes().size(), 40u);
  const std::size_t from = 10, to = closer.keyframes().size() / 2;
  const Pose2 truth_between = Between(closer.keyframes()[from].map_from_robot, closer.keyframes()[to].map_from_robot);
  const Pose2 wrong = truth_between * Pose2(5.0, 0.0, 0.3);
  const bool kept = closer.AddLoopEdge(from, to, wrong, Eigen::Vector3d(1e4, 1e4, 1e4).asDiagonal().toDenseMatrix());
  EXPECT_FALSE(kept);
  EXPECT_LT(MaxError(closer.CorrectedPath(), run.truth), 0.05);
  // A true edge between the same keyframes is kept.
  EXPECT_TRUE(closer.AddLoopEdge(from, to, truth_between, Eigen::Vector3d(1e4, 1e4, 1e4).asDiagonal().toDenseMatrix()));
}

// A corridor whose north wall opens into a room every 2 m (doorways 0.8 m wide, partitions
// between the rooms), seen by a 360-beam laser of 6 m range from `pose`: the points in the robot
// frame.
std::vector<Eigen::Vector2f, Eigen::aligned_allocator<Eigen::Vector2f>> RepeatedDoorsScan(const Pose2& pose) {
  sim::World world;
  world.walls = {{{-10.0, -1.0}, {30.0, -1.0}},
                 {{-10.0, 3.0}, {30.0, 3.0}},
                 {{-10.0, 1.0}, {0.0, 1.0}},
                 {{24.0, 1.0}, {30.0, 1.0}}};
  for (int k = 0; k < 12; ++k) {
    world.walls.push_back({{2.0 * k + 0.8, 1.0}, {2.0 * k + 2.0, 1.0}});  // the wall between two doorways
    world.walls.push_back({{2.0 * k, 1.0}, {2.0 * k, 3.0}});              // the partition between two rooms
  }
  std::vector<Eigen::Vector2f, Eigen::aligned_allocator<Eigen::Vector2f>> points;
  for (int beam = 0; beam < 360; ++beam) {
    const double bearing = beam * M_PI / 180.0;
    if (const auto range = world.CastRay(pose.translation(), pose.theta() + bearing, 6.0))
      points.emplace_back(static_cast<float>(*range * std::cos(bearing)),
                          static_cast<float>(*range * std::sin(bearing)));
  }
  return points;
}

// Down the corridor of repeated doors and back, with the estimate 2 m (one room) off on the way
// back, as drift along a corridor leaves it. Returns the loop edges kept whose measurement is
// more than 0.5 m from the true relative pose.
std::size_t FalseLoopsAlongRepeatedDoors(const LoopCloserOptions& options, std::size_t* kept) {
  LoopCloser closer(options);
  std::vector<Pose2> truth_path, estimate_path;
  for (int i = 0; i <= 200; ++i) truth_path.emplace_back(0.1 * i, 0.0, 0.0);          // east, 20 m
  for (int i = 1; i <= 10; ++i) truth_path.emplace_back(20.0, 0.0, M_PI * i / 10.0);  // turn round
  for (int i = 1; i <= 160; ++i) truth_path.emplace_back(20.0 - 0.1 * i, 0.0, M_PI);  // west, 16 m
  for (std::size_t i = 0; i < truth_path.size(); ++i) {
    // During the turn the estimate slides 2 m east, and stays that far off.
    const double slid = i <= 200 ? 0.0 : std::min(1.0, static_cast<double>(i - 200) / 10.0) * 2.0;
    estimate_path.push_back(Pose2(slid, 0.0, 0.0) * truth_path[i]);
  }
  Frame frame;
  for (std::size_t i = 0; i < truth_path.size(); ++i) {
    frame.index = i;
    frame.increment.mean = i == 0 ? Pose2() : Between(estimate_path[i - 1], estimate_path[i]);
    const double sigma = i > 200 && i <= 210 ? 0.5 : 0.005;  // the turn's estimate is poor
    frame.increment.covariance = Eigen::Vector3d(sigma * sigma, sigma * sigma, 1e-4).asDiagonal();
    frame.map_from_robot.mean = estimate_path[i];
    frame.points_robot = RepeatedDoorsScan(truth_path[i]);
    closer.Update(frame);
  }
  std::size_t wrong = 0;
  for (const std::size_t e : closer.loop_edges()) {
    const PoseEdge& edge = closer.graph().edges[e];
    const Pose2 truth_between = Between(truth_path[closer.keyframes()[edge.from].frame_index],
                                        truth_path[closer.keyframes()[edge.to].frame_index]);
    if (Between(truth_between, edge.measurement).translation().norm() > 0.5) ++wrong;
  }
  *kept = closer.loop_edges().size();
  return wrong;
}

// Matched from a guess one room off, every start near the guess ends on the room next to the
// true one, and the match is tight: the near starts cannot tell. A start a metre off that the
// ICP also accepts, elsewhere, shows that the scan fits twice.
TEST(LoopCloser, WideStartsRejectAMatchOneDoorOff) {
  LoopCloserOptions options;
  options.wide_position_offsets_meters = 0.0;
  std::size_t kept_without = 0, kept_with = 0;
  const std::size_t wrong_without = FalseLoopsAlongRepeatedDoors(options, &kept_without);
  options.wide_position_offsets_meters = 1.0;
  const std::size_t wrong_with = FalseLoopsAlongRepeatedDoors(options, &kept_with);
  std::printf("[ measured ] loop edges kept %zu (%zu a room off) without wide starts, %zu (%zu) with\n", kept_without,
              wrong_without, kept_with, wrong_with);
  EXPECT_GE(wrong_without, 1u) << "the corridor should fool the near starts";
  EXPECT_EQ(wrong_with, 0u);
}

TEST(LoopCloser, OptionsAreValidated) {
  LoopCloserOptions options;
  options.keyframe_distance_meters = 0.0;
  EXPECT_THROW(LoopCloser{options}, std::invalid_argument);
  options = LoopCloserOptions{};
  options.max_search_radius_meters = 1.0;  // below search_radius_meters
  EXPECT_THROW(LoopCloser{options}, std::invalid_argument);
  options = LoopCloserOptions{};
  options.wide_position_offsets_meters = -1.0;
  EXPECT_THROW(LoopCloser{options}, std::invalid_argument);
}

}  // namespace
}  // namespace raslam::loop_closure
