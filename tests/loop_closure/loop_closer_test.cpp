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
  std::printf("[ measured ] %zu frames, %zu keyframes: loop candidates %zu, loop edges kept %zu; "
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

TEST(LoopCloser, OptionsAreValidated) {
  LoopCloserOptions options;
  options.keyframe_distance_meters = 0.0;
  EXPECT_THROW(LoopCloser{options}, std::invalid_argument);
  options = LoopCloserOptions{};
  options.max_search_radius_meters = 1.0;  // below search_radius_meters
  EXPECT_THROW(LoopCloser{options}, std::invalid_argument);
}

}  // namespace
}  // namespace raslam::loop_closure
