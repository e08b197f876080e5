#include "raslam/eval/absolute_trajectory_error.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "test_support.hpp"

namespace raslam::eval {
namespace {

using ::testing::HasSubstr;

// A 200 s drive at 10 Hz: 60 m straight, a half circle of radius 20 m, back, a half circle home.
Pose2 DriveAt(double t) {
  constexpr double kSpeed = 2.0;
  constexpr double kRadius = 20.0;
  const double straight = 60.0;
  const double half = M_PI * kRadius;
  double s = std::fmod(kSpeed * t, 2 * (straight + half));
  if (s < straight) return Pose2(s, 0.0, 0.0);
  s -= straight;
  if (s < half) {
    const double a = s / kRadius;
    return Pose2(straight + kRadius * std::sin(a), kRadius * (1 - std::cos(a)), a);
  }
  s -= half;
  if (s < straight) return Pose2(straight - s, 2 * kRadius, M_PI);
  s -= straight;
  const double a = s / kRadius;
  return Pose2(-kRadius * std::sin(a), kRadius * (1 + std::cos(a)), M_PI + a);
}

Trajectory Drive(double duration_seconds) {
  Trajectory trajectory;
  for (int k = 0; k * 0.1 <= duration_seconds + 1e-9; ++k) {
    trajectory.push_back({std::to_string(k), k * 0.1, DriveAt(k * 0.1)});
  }
  return trajectory;
}

TEST(AlignRigid2D, RecoversAnExactMotion) {
  const Pose2 truth(12.0, -7.0, 2.5);
  std::vector<Eigen::Vector2d> from = {{0, 0}, {3, 1}, {-2, 5}, {4, -4}};
  std::vector<Eigen::Vector2d> to;
  for (const auto& p : from) to.push_back(truth * p);
  EXPECT_TRUE(testing::PosesNear(truth, AlignRigid2D(from, to), 1e-12, 1e-12));
  // Inverse round trip: aligning back gives the inverse.
  EXPECT_TRUE(testing::PosesNear(truth.inverse(), AlignRigid2D(to, from), 1e-12, 1e-12));
  EXPECT_TRUE(testing::PosesNear(Pose2(), AlignRigid2D(from, from), 1e-12, 1e-12));
}

TEST(AlignRigid2D, OnePairTranslatesAndSizesMustAgree) {
  EXPECT_TRUE(testing::PosesNear(Pose2(1, 2, 0), AlignRigid2D({{1, 1}}, {{2, 3}}), 1e-12, 0));
  EXPECT_TRUE(testing::PosesNear(Pose2(), AlignRigid2D({}, {}), 0, 0));
  EXPECT_THROW(AlignRigid2D({{1, 1}}, {}), std::invalid_argument);
}

TEST(EvaluateAbsoluteTrajectory, ExactFixesGiveZeroErrorAndTheTransform) {
  const Trajectory trajectory = Drive(100.0);
  const Pose2 gps_from_trajectory(-67.0, -41.0, -0.6);
  std::vector<PositionFix> fixes;
  // Between trajectory poses (0.05 s off the 10 Hz grid): interpolation is exercised. On the
  // straight the position is linear in time, so the interpolation is exact there.
  for (double t = 0.05; t < 30.0; t += 0.2) {
    fixes.push_back({t, gps_from_trajectory * DriveAt(t).translation()});
  }
  const AbsoluteTrajectoryErrors errors = EvaluateAbsoluteTrajectory(trajectory, fixes);
  ASSERT_TRUE(errors.aligned);
  EXPECT_EQ(errors.used, fixes.size());
  EXPECT_EQ(errors.gated(), 0u);
  EXPECT_LT(errors.max_meters, 1e-9);
  EXPECT_TRUE(testing::PosesNear(gps_from_trajectory, errors.reference_from_trajectory, 1e-9, 1e-9));
}

TEST(EvaluateAbsoluteTrajectory, NoisyFixesWithJumpsRecoverTheTransformAndGateTheJumps) {
  const double duration = 200.0;
  const Trajectory trajectory = Drive(duration);
  const Pose2 gps_from_trajectory(-67.0, -41.0, -0.6);
  const double sigma = 0.5;  // per axis: E|r|² = 2σ², RMSE ≈ 0.707 m
  std::mt19937 random(42);
  std::normal_distribution<double> noise(0.0, sigma);
  std::uniform_real_distribution<double> angle(-M_PI, M_PI);
  std::vector<PositionFix> fixes;
  std::size_t faults = 0;
  int index = 0;
  for (double t = 0.05; t < duration; t += 0.2, ++index) {
    Eigen::Vector2d p = gps_from_trajectory * DriveAt(t).translation() + Eigen::Vector2d(noise(random), noise(random));
    if (index % 50 == 25) {  // a single-fix jump of 15 ... 40 m
      const double a = angle(random);
      p += (15.0 + 25.0 * (index % 7) / 6.0) * Eigen::Vector2d(std::cos(a), std::sin(a));
      ++faults;
    } else if (index >= 600 && index < 620) {  // a lasting 8 m shift, 4 s long
      p += Eigen::Vector2d(8.0, 0.0);
      ++faults;
    }
    fixes.push_back({t, p});
  }
  const AbsoluteTrajectoryErrors errors = EvaluateAbsoluteTrajectory(trajectory, fixes);
  ASSERT_TRUE(errors.aligned);
  EXPECT_EQ(errors.fixes, fixes.size());
  EXPECT_EQ(errors.outside_trajectory, 0u);
  EXPECT_GT(errors.gated_by_speed, 0u);     // the jumps
  EXPECT_GT(errors.gated_by_residual, 0u);  // the rest of the lasting shift
  // Every fault, and at most 1 % of the good fixes (the Rayleigh tail beyond 3 medians is 0.2 %).
  EXPECT_GE(errors.gated(), faults);
  EXPECT_LE(errors.gated(), faults + fixes.size() / 100);
  EXPECT_EQ(errors.used + errors.gated(), fixes.size());
  // The estimate's own spread with ~960 fixes: σ/√N = 0.016 m for the centroid and
  // σ/√Σ|p − p̄|² = 0.0005 rad, which moves the translation by another 0.015 m at the
  // trajectory's centroid, 28 m from its origin. Allowed: about 5 of those.
  EXPECT_TRUE(testing::PosesNear(gps_from_trajectory, errors.reference_from_trajectory, 0.1, 0.003));
  EXPECT_NEAR(errors.rmse_meters, std::sqrt(2.0) * sigma, 0.05);  // its spread: 0.011 m
  EXPECT_NEAR(errors.median_meters, 1.1774 * sigma, 0.05);        // Rayleigh median σ√(2 ln 2)
  EXPECT_LT(errors.max_meters, 3.0);                              // no fault (>= 8 m off) is in use

  // Without the gates the faults dominate.
  AbsoluteTrajectoryOptions ungated;
  ungated.max_speed_meters_per_second = 1e9;
  ungated.residual_gate_rounds = 0;
  const AbsoluteTrajectoryErrors raw = EvaluateAbsoluteTrajectory(trajectory, fixes, ungated);
  EXPECT_EQ(raw.gated(), 0u);
  EXPECT_GT(raw.rmse_meters, 2.0 * errors.rmse_meters);
}

TEST(EvaluateAbsoluteTrajectory, SpeedGateDropsASpikeButNotTheReturnFromIt) {
  Trajectory trajectory;
  for (int k = 0; k <= 10; ++k) trajectory.push_back({std::to_string(k), k * 1.0, Pose2(k, 0, 0)});
  std::vector<PositionFix> fixes;
  for (int k = 0; k <= 10; ++k) fixes.push_back({k * 1.0, Eigen::Vector2d(k, 0)});
  fixes[5].position_meters.y() += 30.0;  // 30 m in 1 s, and back
  AbsoluteTrajectoryOptions options;
  options.residual_gate_rounds = 0;
  const AbsoluteTrajectoryErrors errors = EvaluateAbsoluteTrajectory(trajectory, fixes, options);
  EXPECT_EQ(errors.gated_by_speed, 1u);
  EXPECT_EQ(errors.gated_by_residual, 0u);
  EXPECT_EQ(errors.used, 10u);
  EXPECT_LT(errors.rmse_meters, 1e-9);
}

TEST(EvaluateAbsoluteTrajectory, FixesOutsideTheTrajectoryOrInItsGapsAreNotCompared) {
  // Poses at 0 ... 4 s and 10 ... 14 s: a 6 s gap.
  Trajectory trajectory;
  for (int k = 0; k <= 4; ++k) trajectory.push_back({"a", k * 1.0, Pose2(k, 0, 0)});
  for (int k = 10; k <= 14; ++k) trajectory.push_back({"b", k * 1.0, Pose2(k, 1, 0)});
  std::vector<PositionFix> fixes;
  for (double t : {-1.0, 0.0, 2.5, 4.0, 7.0, 10.0, 12.0, 14.0, 15.0}) {
    fixes.push_back({t, Eigen::Vector2d(t, t >= 10.0 ? 1.0 : 0.0)});
  }
  AbsoluteTrajectoryOptions options;
  options.max_speed_meters_per_second = 1e9;
  const AbsoluteTrajectoryErrors errors = EvaluateAbsoluteTrajectory(trajectory, fixes, options);
  EXPECT_EQ(errors.outside_trajectory, 3u);  // -1 s, 7 s (in the gap), 15 s
  EXPECT_EQ(errors.used, 6u);
  EXPECT_LT(errors.max_meters, 1e-9);
}

TEST(EvaluateAbsoluteTrajectory, TooFewFixesLeaveItUnaligned) {
  const Trajectory trajectory = Drive(10.0);
  const AbsoluteTrajectoryErrors errors = EvaluateAbsoluteTrajectory(trajectory, {{1.0, Eigen::Vector2d(2, 0)}});
  EXPECT_FALSE(errors.aligned);
  EXPECT_EQ(errors.used, 0u);
  EXPECT_EQ(errors.rmse_meters, 0.0);
}

TEST(EvaluateAbsoluteTrajectory, InvalidOptionsNameTheField) {
  AbsoluteTrajectoryOptions options;
  options.residual_gate_factor = 0.0;
  try {
    EvaluateAbsoluteTrajectory(Drive(1.0), {}, options);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("residual_gate_factor"));
  }
}

}  // namespace
}  // namespace raslam::eval
