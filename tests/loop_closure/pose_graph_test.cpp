#include "raslam/loop_closure/pose_graph.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

#include "raslam/loop_closure/initialization.hpp"
#include "synthetic_graph.hpp"
#include "test_support.hpp"

namespace raslam::loop_closure {
namespace {

using testing::MakeSquareLaps;
using testing::MaxPositionError;
using testing::SyntheticOptions;

// Central differences of EdgeError in the optimizer's additive coordinates; the angle of the
// difference is wrapped so a wrap of the error itself does not show as a huge slope.
Eigen::Matrix3d NumericJacobian(const Pose2& xi, const Pose2& xj, const Pose2& z, bool of_first) {
  constexpr double kStep = 1e-6;
  Eigen::Matrix3d jacobian;
  for (int c = 0; c < 3; ++c) {
    Eigen::Vector3d delta = Eigen::Vector3d::Zero();
    delta[c] = kStep;
    const Pose2 base = of_first ? xi : xj;
    const Pose2 plus = Pose2::FromVector(base.vector() + delta);
    const Pose2 minus = Pose2::FromVector(base.vector() - delta);
    const Eigen::Vector3d e_plus = of_first ? EdgeError(plus, xj, z) : EdgeError(xi, plus, z);
    const Eigen::Vector3d e_minus = of_first ? EdgeError(minus, xj, z) : EdgeError(xi, minus, z);
    Eigen::Vector3d difference = e_plus - e_minus;
    difference[2] = NormalizeAngle(difference[2]);
    jacobian.col(c) = difference / (2.0 * kStep);
  }
  return jacobian;
}

TEST(EdgeError, IsZeroWhenTheMeasurementIsTheRelativePose) {
  const Pose2 xi(1.0, -2.0, 3.0), xj(-4.0, 0.5, -2.9);
  const Eigen::Vector3d e = EdgeError(xi, xj, Between(xi, xj));
  EXPECT_LT(e.norm(), 1e-12) << e.transpose();
}

TEST(EdgeError, IsTheMeasurementsInverseAppliedToTheRelativePoseWithTheAngleWrapped) {
  const Pose2 xi(0.0, 0.0, 3.0), xj(0.0, 0.0, -3.0);  // θⱼ − θᵢ = −6 rad ≡ 0.283 rad
  const Pose2 z(1.0, 0.0, 0.0);
  const Eigen::Vector3d e = EdgeError(xi, xj, z);
  const Eigen::Vector3d expected = (z.inverse() * Between(xi, xj)).vector();
  EXPECT_NEAR(e[0], -1.0, 1e-12);
  EXPECT_NEAR(e[1], 0.0, 1e-12);
  EXPECT_NEAR(e[2], 2.0 * M_PI - 6.0, 1e-12);
  EXPECT_LT((e - expected).norm(), 1e-12);
}

TEST(EdgeJacobians, MatchNumericDifferences) {
  std::mt19937 random(3);
  std::uniform_real_distribution<double> position(-10.0, 10.0), angle(-M_PI, M_PI);
  for (int trial = 0; trial < 50; ++trial) {
    const Pose2 xi(position(random), position(random), angle(random));
    const Pose2 xj(position(random), position(random), angle(random));
    const Pose2 z(position(random) / 5, position(random) / 5, angle(random));
    Eigen::Matrix3d d_xi, d_xj;
    EdgeJacobians(xi, xj, z, &d_xi, &d_xj);
    EXPECT_TRUE(d_xi.isApprox(NumericJacobian(xi, xj, z, true), 1e-6)) << "trial " << trial << "\n"
                                                                       << d_xi << "\nnumeric\n"
                                                                       << NumericJacobian(xi, xj, z, true);
    EXPECT_TRUE(d_xj.isApprox(NumericJacobian(xi, xj, z, false), 1e-6)) << "trial " << trial << "\n"
                                                                        << d_xj << "\nnumeric\n"
                                                                        << NumericJacobian(xi, xj, z, false);
  }
}

TEST(ChiSquare, SumsTheEdgesWeightedByTheirInformation) {
  PoseGraph graph;
  graph.AddVertex(0, Pose2());
  graph.AddVertex(1, Pose2(1.0, 0.0, 0.0));
  graph.AddEdge(0, 1, Pose2(1.5, 0.0, 0.0), Eigen::Vector3d(4.0, 1.0, 1.0).asDiagonal());
  graph.AddEdge(1, 0, Pose2(-1.0, 0.0, 0.1), Eigen::Matrix3d::Identity());
  EXPECT_NEAR(EdgeChiSquare(graph, graph.edges[0]), 4.0 * 0.25, 1e-12);
  const Eigen::Vector3d e1 = EdgeError(graph, graph.edges[1]);
  EXPECT_NEAR(ChiSquare(graph), 1.0 + e1.squaredNorm(), 1e-12);
}

TEST(PoseGraph, AddEdgeRejectsUnknownVerticesAndSelfLoops) {
  PoseGraph graph;
  graph.AddVertex(0, Pose2());
  EXPECT_THROW(graph.AddEdge(0, 1, Pose2(), Eigen::Matrix3d::Identity()), std::invalid_argument);
  EXPECT_THROW(graph.AddEdge(0, 0, Pose2(), Eigen::Matrix3d::Identity()), std::invalid_argument);
}

TEST(RobustCost, HuberIsQuadraticInsideTheWidthAndLinearOutside) {
  EXPECT_DOUBLE_EQ(RobustCost(RobustKernel::kHuber, 2.0, 3.0), 3.0);
  EXPECT_DOUBLE_EQ(RobustCost(RobustKernel::kHuber, 2.0, 16.0), 2.0 * 2.0 * 4.0 - 4.0);
  EXPECT_NEAR(RobustCost(RobustKernel::kCauchy, 2.0, 4.0), 4.0 * std::log(2.0), 1e-12);
  EXPECT_DOUBLE_EQ(RobustCost(RobustKernel::kNone, 2.0, 16.0), 16.0);
}

// Exact measurements, poses disturbed: both algorithms must go back to the truth (χ² = 0).
class OptimizeToTruth : public ::testing::TestWithParam<Algorithm> {};

TEST_P(OptimizeToTruth, RecoversTheTrueGraphFromDisturbedPoses) {
  auto world = MakeSquareLaps();
  std::mt19937 random(11);
  std::normal_distribution<double> noise(0.0, 0.3);
  for (std::size_t v = 1; v < world.graph.size(); ++v) {
    const Pose2& p = world.truth[v];
    world.graph.poses[v] = Pose2(p.x() + noise(random), p.y() + noise(random), p.theta() + 0.3 * noise(random));
  }
  OptimizerOptions options;
  options.algorithm = GetParam();
  const OptimizationResult result = Optimize(world.graph, options);
  EXPECT_TRUE(result.converged);
  EXPECT_FALSE(result.solver_failed);
  EXPECT_GT(result.initial_chi_square, 1e3);
  EXPECT_LT(result.final_chi_square, 1e-12);
  EXPECT_GT(result.iterations, 0);
  for (std::size_t v = 0; v < world.truth.size(); ++v)
    EXPECT_TRUE(::raslam::testing::PosesNear(world.truth[v], world.graph.poses[v], 1e-7, 1e-7)) << "vertex " << v;
}

INSTANTIATE_TEST_SUITE_P(Algorithms, OptimizeToTruth,
                         ::testing::Values(Algorithm::kGaussNewton, Algorithm::kLevenbergMarquardt),
                         [](const ::testing::TestParamInfo<Algorithm>& info) {
                           return std::string(info.param == Algorithm::kGaussNewton ? "GaussNewton"
                                                                                    : "LevenbergMarquardt");
                         });

TEST(Optimize, NoisyMeasurementsGiveAGraphNearTheTruthAndLowerChiSquare) {
  SyntheticOptions synthetic;
  synthetic.translation_stddev_meters = 0.02;
  synthetic.rotation_stddev_radians = 0.01;
  auto world = MakeSquareLaps(synthetic);
  InitializeChain(world.graph);
  const double odometry_error = MaxPositionError(world.graph, world.truth);
  const OptimizationResult result = Optimize(world.graph);
  EXPECT_TRUE(result.converged);
  EXPECT_LT(result.final_chi_square, result.initial_chi_square);
  // χ² at the optimum is about 3·edges − 3·free poses for correct noise models.
  const double dof = 3.0 * static_cast<double>(world.graph.edges.size()) - 3.0 * (world.graph.size() - 1);
  EXPECT_GT(result.final_chi_square, 0.3 * dof);
  EXPECT_LT(result.final_chi_square, 2.0 * dof);
  EXPECT_LT(MaxPositionError(world.graph, world.truth), 0.3);
  EXPECT_LT(MaxPositionError(world.graph, world.truth), odometry_error);
}

TEST(Optimize, KeepsTheFixedVertexWhereItIs) {
  auto world = MakeSquareLaps();
  world.graph.fixed_vertex = 5;
  const Pose2 held(3.0, -1.0, 0.4);
  world.graph.poses[5] = held;
  Optimize(world.graph);
  EXPECT_TRUE(::raslam::testing::PosesNear(held, world.graph.poses[5], 0.0, 0.0));
  EXPECT_LT(ChiSquare(world.graph), 1e-12);
}

TEST(Optimize, RejectsInvalidOptions) {
  auto world = MakeSquareLaps();
  OptimizerOptions options;
  options.kernel_width = 0.0;
  EXPECT_THROW(Optimize(world.graph, options), std::invalid_argument);
  options = {};
  options.max_iterations = -1;
  EXPECT_THROW(Optimize(world.graph, options), std::invalid_argument);
  options = {};
  options.initial_lambda = 0.0;
  EXPECT_THROW(Optimize(world.graph, options), std::invalid_argument);
}

TEST(Optimize, ReportsASolverFailureForAVertexWithoutEdges) {
  auto world = MakeSquareLaps();
  world.graph.AddVertex(999, Pose2(1.0, 1.0, 0.0));  // nothing ties it down
  OptimizerOptions options;
  options.algorithm = Algorithm::kGaussNewton;
  const OptimizationResult result = Optimize(world.graph, options);
  EXPECT_TRUE(result.solver_failed);
  EXPECT_FALSE(result.converged);
}

// One wrong loop edge (pose 30 said to be 4 m from where pose 6 saw it, with high confidence):
// least squares bends the whole graph towards it, a robust kernel gives it almost no weight.
class RobustKernels : public ::testing::TestWithParam<RobustKernel> {};

TEST_P(RobustKernels, DownWeightAnInjectedWrongLoopEdge) {
  SyntheticOptions synthetic;
  synthetic.translation_stddev_meters = 0.01;
  synthetic.rotation_stddev_radians = 0.005;
  auto world = MakeSquareLaps(synthetic);
  const std::size_t wrong = world.graph.edges.size();
  world.graph.AddEdge(6, 30, Pose2(4.0, 3.0, 1.0), world.graph.edges.back().information);
  InitializeChain(world.graph);
  PoseGraph plain = world.graph;

  OptimizerOptions options;
  const OptimizationResult least_squares = Optimize(plain, options);
  ASSERT_TRUE(least_squares.converged);
  const double plain_error = MaxPositionError(plain, world.truth);
  EXPECT_GT(plain_error, 0.5) << "the wrong edge should distort the least-squares solution";

  options.kernel = GetParam();
  options.kernel_width = 3.0;
  const OptimizationResult robust = Optimize(world.graph, options);
  EXPECT_TRUE(robust.converged);
  EXPECT_LT(robust.final_robust_chi_square, robust.initial_robust_chi_square);
  EXPECT_LT(MaxPositionError(world.graph, world.truth), 0.1);
  EXPECT_GT(EdgeChiSquare(world.graph, world.graph.edges[wrong]), 1e4) << "the outlier stays unexplained";
}

INSTANTIATE_TEST_SUITE_P(Kernels, RobustKernels, ::testing::Values(RobustKernel::kHuber, RobustKernel::kCauchy),
                         [](const ::testing::TestParamInfo<RobustKernel>& info) {
                           return std::string(info.param == RobustKernel::kHuber ? "Huber" : "Cauchy");
                         });

}  // namespace
}  // namespace raslam::loop_closure
