#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "raslam/eval/relation_metric.hpp"
#include "test_support.hpp"

namespace raslam::eval {
namespace {

// Three poses: at the origin, 1 m ahead, and 1 m to the left of that facing +y.
Trajectory SmallTrajectory() {
  return {{"1", 1.0, Pose2(0.0, 0.0, 0.0)}, {"2", 2.0, Pose2(1.0, 0.0, 0.0)}, {"3", 3.0, Pose2(1.0, 1.0, M_PI / 2.0)}};
}

TEST(EvaluateRelations, MatchesHandComputedErrors) {
  // Estimated relative poses δ = x_t1⁻¹ · x_t2 of SmallTrajectory():
  //   (1,2): (1, 0, 0)   (2,3): (0, 1, π/2)   (1,3): (1, 1, π/2)
  const std::vector<Relation> relations = {
      // δ* = (1.1, 0, 0): e = (1,0,0)·(-1.1,0,0) = (-0.1, 0, 0) → 0.1 m, 0 rad.
      {"1", "2", Pose2(1.1, 0.0, 0.0)},
      // δ* = (0, 1.2, π/2), δ*⁻¹ = (-1.2, 0, -π/2);
      // e = (0,1,π/2)·(-1.2,0,-π/2) = (0 + R(π/2)(-1.2,0), 0) = (0, 1 - 1.2, 0) → 0.2 m, 0 rad.
      {"2", "3", Pose2(0.0, 1.2, M_PI / 2.0)},
      // δ* = (1, 1, π/2 - 0.3): same translation, 0.3 rad less rotation.
      // e = (t - R(θ - θ*) t*, θ - θ*) with t = t* = (1, 1), θ - θ* = 0.3:
      //   (1 - (cos .3 - sin .3), 1 - (sin .3 + cos .3)) = (0.340184, -0.250857)
      //   |trans(e)| = 2·√2·sin(0.15) = 0.422675 m, |rot(e)| = 0.3 rad.
      // (The other order, δ*⁻¹·δ = (R(-θ*)(t - t*), 0.3), would give 0 m: the order matters.)
      {"1", "3", Pose2(1.0, 1.0, M_PI / 2.0 - 0.3)},
  };
  const RelationErrors errors = EvaluateRelations(relations, SmallTrajectory());

  EXPECT_EQ(errors.relations_used, 3u);
  EXPECT_EQ(errors.relations_missing, 0u);
  ASSERT_EQ(errors.translation_errors_meters.size(), 3u);
  ASSERT_EQ(errors.rotation_errors_radians.size(), 3u);
  const double third = 2.0 * std::sqrt(2.0) * std::sin(0.15);  // 0.4226749
  EXPECT_NEAR(errors.translation_errors_meters[0], 0.1, 1e-12);
  EXPECT_NEAR(errors.translation_errors_meters[1], 0.2, 1e-12);
  EXPECT_NEAR(errors.translation_errors_meters[2], third, 1e-12);
  EXPECT_NEAR(errors.rotation_errors_radians[0], 0.0, 1e-12);
  EXPECT_NEAR(errors.rotation_errors_radians[1], 0.0, 1e-12);
  EXPECT_NEAR(errors.rotation_errors_radians[2], 0.3, 1e-12);

  // Translation: mean = (0.1 + 0.2 + 0.4226749) / 3 = 0.2408916;
  //   deviations -0.1408916, -0.0408916, 0.1817832; squares sum 0.0545680; /3 → std 0.1348675.
  EXPECT_NEAR(errors.translation_meters.mean, 0.2408916, 1e-7);
  EXPECT_NEAR(errors.translation_meters.stddev, 0.1348675, 1e-7);
  // Squared translation: 0.01, 0.04, 8·sin²(0.15) = 0.1786540; mean 0.0762180, std 0.0734614.
  EXPECT_NEAR(errors.translation_squared_square_meters.mean, 0.0762180, 1e-7);
  EXPECT_NEAR(errors.translation_squared_square_meters.stddev, 0.0734614, 1e-7);
  // Rotation: 0, 0, 0.3 → mean 0.1, std √((0.01 + 0.01 + 0.04) / 3) = √0.02 = 0.1414214.
  EXPECT_NEAR(errors.rotation_radians.mean, 0.1, 1e-12);
  EXPECT_NEAR(errors.rotation_radians.stddev, std::sqrt(0.02), 1e-12);
  // Squared rotation: 0, 0, 0.09 → mean 0.03, std √((0.0009 + 0.0009 + 0.0036) / 3) = √0.0018.
  EXPECT_NEAR(errors.rotation_squared_square_radians.mean, 0.03, 1e-12);
  EXPECT_NEAR(errors.rotation_squared_square_radians.stddev, std::sqrt(0.0018), 1e-12);
}

TEST(EvaluateRelations, CountsAndSkipsRelationsWithMissingTimestamps) {
  const std::vector<Relation> relations = {
      {"1", "2", Pose2(1.1, 0.0, 0.0)},    // used: 0.1 m
      {"1", "99", Pose2(0.0, 0.0, 0.0)},   // second end absent
      {"1.0", "2", Pose2(0.0, 0.0, 0.0)},  // "1.0" is not "1": matching is by exact text
      {"77", "78", Pose2(0.0, 0.0, 0.0)},  // both ends absent, counted once
  };
  const RelationErrors errors = EvaluateRelations(relations, SmallTrajectory());
  EXPECT_EQ(errors.relations_used, 1u);
  EXPECT_EQ(errors.relations_missing, 3u);
  ASSERT_EQ(errors.translation_errors_meters.size(), 1u);
  EXPECT_NEAR(errors.translation_meters.mean, 0.1, 1e-12);
  EXPECT_NEAR(errors.translation_meters.stddev, 0.0, 1e-12);
}

TEST(EvaluateRelations, NoUsableRelationGivesZeroStatistics) {
  const RelationErrors errors = EvaluateRelations({{"5", "6", Pose2(1.0, 2.0, 0.5)}}, SmallTrajectory());
  EXPECT_EQ(errors.relations_used, 0u);
  EXPECT_EQ(errors.relations_missing, 1u);
  EXPECT_TRUE(errors.translation_errors_meters.empty());
  EXPECT_EQ(errors.translation_meters.mean, 0.0);
  EXPECT_EQ(errors.translation_meters.stddev, 0.0);
  EXPECT_EQ(errors.rotation_radians.mean, 0.0);
  EXPECT_EQ(errors.rotation_squared_square_radians.stddev, 0.0);
}

// A wandering trajectory and relations between all pairs of some of its poses.
struct RandomCase {
  Trajectory trajectory;
  std::vector<Relation> relations;
};

RandomCase MakeRandomCase(double relation_noise) {
  std::mt19937 rng(7);
  std::normal_distribution<double> step(0.0, 0.5), noise(0.0, relation_noise);
  RandomCase out;
  Pose2 pose(2.0, -1.0, 0.4);
  for (int i = 0; i < 40; ++i) {
    out.trajectory.push_back({std::to_string(10 + i) + ".5", 10.5 + i, pose});
    pose = pose * Pose2(0.5 + step(rng), step(rng), step(rng));
  }
  for (std::size_t i = 0; i < out.trajectory.size(); i += 3) {
    for (std::size_t j = i + 1; j < out.trajectory.size(); j += 5) {
      const Pose2 truth = Between(out.trajectory[i].pose, out.trajectory[j].pose);
      out.relations.push_back({out.trajectory[i].timestamp, out.trajectory[j].timestamp,
                               truth * Pose2(noise(rng), noise(rng), noise(rng))});
    }
  }
  return out;
}

TEST(EvaluateRelations, PerfectTrajectoryHasZeroError) {
  const RandomCase perfect = MakeRandomCase(0.0);
  const RelationErrors errors = EvaluateRelations(perfect.relations, perfect.trajectory);
  EXPECT_EQ(errors.relations_used, perfect.relations.size());
  EXPECT_GT(errors.relations_used, 50u);
  EXPECT_NEAR(errors.translation_meters.mean, 0.0, 1e-9);
  EXPECT_NEAR(errors.rotation_radians.mean, 0.0, 1e-12);
  for (const double e : errors.translation_errors_meters) EXPECT_NEAR(e, 0.0, 1e-9);
}

TEST(EvaluateRelations, ErrorsAreInvariantUnderAGlobalRigidTransform) {
  const RandomCase noisy = MakeRandomCase(0.05);
  const RelationErrors original = EvaluateRelations(noisy.relations, noisy.trajectory);
  ASSERT_GT(original.translation_meters.mean, 1e-3);  // there is an error to preserve

  const Pose2 moved_from_original(-13.0, 42.0, 2.2);
  Trajectory moved = noisy.trajectory;
  for (StampedPose& stamped : moved) stamped.pose = moved_from_original * stamped.pose;
  const RelationErrors after = EvaluateRelations(noisy.relations, moved);

  ASSERT_EQ(after.translation_errors_meters.size(), original.translation_errors_meters.size());
  for (std::size_t k = 0; k < original.translation_errors_meters.size(); ++k) {
    EXPECT_NEAR(after.translation_errors_meters[k], original.translation_errors_meters[k], 1e-9);
    EXPECT_NEAR(after.rotation_errors_radians[k], original.rotation_errors_radians[k], 1e-9);
  }
  EXPECT_NEAR(after.translation_meters.mean, original.translation_meters.mean, 1e-9);
  EXPECT_NEAR(after.rotation_radians.stddev, original.rotation_radians.stddev, 1e-9);
}

}  // namespace
}  // namespace raslam::eval
