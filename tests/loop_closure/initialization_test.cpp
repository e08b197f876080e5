#include "raslam/loop_closure/initialization.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "synthetic_graph.hpp"
#include "test_support.hpp"

namespace raslam::loop_closure {
namespace {

using testing::MakeSquareLaps;
using testing::MaxPositionError;
using testing::SyntheticOptions;

void ForgetPoses(PoseGraph* graph) {
  for (Pose2& pose : graph->poses) pose = Pose2();
}

// Exact measurements: every initialisation reproduces the truth.
class ExactInitialization : public ::testing::TestWithParam<Initialization> {};

TEST_P(ExactInitialization, ReproducesTheTruthFromExactEdges) {
  auto world = MakeSquareLaps();
  ForgetPoses(&world.graph);
  Initialize(world.graph, GetParam());
  for (std::size_t v = 0; v < world.truth.size(); ++v)
    EXPECT_TRUE(::raslam::testing::PosesNear(world.truth[v], world.graph.poses[v], 1e-9, 1e-9)) << "vertex " << v;
}

INSTANTIATE_TEST_SUITE_P(Initializations, ExactInitialization,
                         ::testing::Values(Initialization::kChain, Initialization::kSpanningTree,
                                           Initialization::kLago),
                         [](const ::testing::TestParamInfo<Initialization>& info) { return ToString(info.param); });

TEST(Initialization, KeepsTheFixedVertexPose) {
  auto world = MakeSquareLaps();
  world.graph.fixed_vertex = 7;
  const Pose2 held = world.truth[7];
  for (Initialization init : {Initialization::kChain, Initialization::kSpanningTree, Initialization::kLago}) {
    ForgetPoses(&world.graph);
    world.graph.poses[7] = held;
    Initialize(world.graph, init);
    EXPECT_LT(MaxPositionError(world.graph, world.truth), 1e-9) << ToString(init);
  }
}

TEST(Initialization, ChainFallsBackToTheTreeWhereASequentialEdgeIsMissing) {
  auto world = MakeSquareLaps();
  // Remove the odometry edge 10 -> 11: vertex 11 on is reached through the loop edges.
  for (std::size_t k = 0; k < world.graph.edges.size(); ++k) {
    if (world.graph.edges[k].from == 10 && world.graph.edges[k].to == 11) {
      world.graph.edges.erase(world.graph.edges.begin() + static_cast<long>(k));
      break;
    }
  }
  ForgetPoses(&world.graph);
  InitializeChain(world.graph);
  EXPECT_LT(MaxPositionError(world.graph, world.truth), 1e-9);
}

TEST(Initialization, DisconnectedGraphIsAnErrorNamingTheVertex) {
  auto world = MakeSquareLaps();
  world.graph.AddVertex(4242, Pose2());
  for (Initialization init : {Initialization::kChain, Initialization::kSpanningTree, Initialization::kLago}) {
    try {
      Initialize(world.graph, init);
      FAIL() << ToString(init) << " accepted a disconnected graph";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("4242"), std::string::npos) << e.what();
    }
  }
}

// Heading drift of 0.05 rad a step over three laps: the chained odometry is more than π off by the
// last lap, so loop edges meet wrapped rotation errors. LAGO unwraps them against the spanning tree
// and lands near the truth; the chain does not.
TEST(Lago, StartsNearTheTruthWhereTheOdometryChainHasDriftedBeyondPi) {
  SyntheticOptions synthetic;
  synthetic.laps = 3;
  synthetic.poses_per_side = 10;
  auto world = MakeSquareLaps(synthetic);
  for (PoseEdge& edge : world.graph.edges)
    if (edge.to == edge.from + 1) edge.measurement = edge.measurement * Pose2(0.0, 0.0, 0.05);
  for (PoseEdge& edge : world.graph.edges)
    if (edge.to == edge.from + 1) edge.information(2, 2) = 1.0;  // odometry heading is poor
  InitializeChain(world.graph);
  const double drift = std::abs(NormalizeAngle(world.graph.poses.back().theta() - world.truth.back().theta()));
  const double chain_error = MaxPositionError(world.graph, world.truth);
  EXPECT_GT(chain_error, 5.0);
  InitializeLago(world.graph);
  EXPECT_LT(MaxPositionError(world.graph, world.truth), 0.1 * chain_error) << "chain heading drift " << drift;
  const OptimizationResult result = Optimize(world.graph);
  EXPECT_TRUE(result.converged);
  EXPECT_LT(MaxPositionError(world.graph, world.truth), 1.0);
}

TEST(Initialization, NamesRoundTrip) {
  for (Initialization init :
       {Initialization::kFile, Initialization::kChain, Initialization::kSpanningTree, Initialization::kLago})
    EXPECT_EQ(ParseInitialization(ToString(init)), init);
  EXPECT_THROW(ParseInitialization("odometry"), std::invalid_argument);
}

}  // namespace
}  // namespace raslam::loop_closure
