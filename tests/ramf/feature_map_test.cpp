#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "landmark_fixtures.hpp"
#include "raslam/ramf/feature_map.hpp"
#include "test_support.hpp"

namespace raslam::ramf {
namespace {

using raslam::testing::ExactPose;
using raslam::testing::NoFusion;
using raslam::testing::Observe;

// A second observation of a landmark is the EKF update with H = I: for equal variances the mean
// is the average and the variance halves.
TEST(FeatureMap, AbsoluteFilterIsTheKalmanUpdate) {
  FeatureMap map(NoFusion());
  map.Update({Observe(5.0, 0.0)}, {-1}, ExactPose(), Pose2());
  ASSERT_EQ(map.landmarks().size(), 1u);
  EXPECT_FALSE(map.landmarks()[0].confirmed());
  const std::vector<long> a = map.Associate({Observe(5.1, 0.05)}, ExactPose());
  ASSERT_EQ(a, std::vector<long>{0});
  map.Update({Observe(5.1, 0.05)}, a, ExactPose(), Pose2());
  const Landmark& l = map.landmarks()[0];
  EXPECT_NEAR(l.position.x(), 5.05, 1e-12);
  EXPECT_NEAR(l.position.y(), 0.025, 1e-12);
  EXPECT_NEAR(l.covariance(0, 0), 0.005, 1e-12);
  EXPECT_NEAR(l.covariance(0, 1), 0.0, 1e-12);
  EXPECT_EQ(l.times_seen, 2u);
  EXPECT_TRUE(l.confirmed());
}

// A detection whose radius variance and centre-radius covariance are given, as the tree
// extractor reports them.
FeatureObservation ObserveWithRadius(double x, double radius, double radius_variance, double center_radius_covariance) {
  FeatureObservation o = Observe(x, 0.0, 0.02, radius);
  o.radius_variance = radius_variance;
  o.center_radius_covariance = Eigen::Vector2d(center_radius_covariance, 0.0);
  return o;
}

// The landmark's radius is the inverse-variance mean of the detections', and an associated
// detection is used with its centre conditioned on that radius. Hand-computed: the second
// detection (radius 0.23, variance 3e-4, centre-radius covariance 2e-4) is moved by
// 2e-4 / (3e-4 + 1e-4) × (0.2 − 0.23) = −0.015 m, from 5.015 m back to 5.0 m, so the landmark
// does not move; its radius moves by 1e-4 / (1e-4 + 3e-4) × 0.03 = 0.0075 m.
TEST(FeatureMap, RadiusIsTheInverseVarianceMeanAndSharpensTheCentre) {
  FeatureMap map(NoFusion());
  map.Update({ObserveWithRadius(5.0, 0.2, 1e-4, 0.5e-4)}, {-1}, ExactPose(), Pose2());
  const FeatureObservation second = ObserveWithRadius(5.015, 0.23, 3e-4, 2e-4);
  const FeatureObservation used = FeatureMap::AsObservationOf(second, map.landmarks()[0]);
  EXPECT_NEAR(used.center_robot.x(), 5.0, 1e-12);
  EXPECT_NEAR(used.covariance(0, 0), 0.02 * 0.02 - 2e-4 * 2e-4 / 4e-4, 1e-15);
  map.Update({second}, {0}, ExactPose(), Pose2());
  const Landmark& l = map.landmarks()[0];
  EXPECT_NEAR(l.position.x(), 5.0, 1e-12);
  EXPECT_NEAR(l.radius_meters, 0.2075, 1e-12);
  EXPECT_NEAR(l.radius_variance, 0.75e-4, 1e-15);
}

// A round trunk's radii agree within their noise: no shape variance. An object whose fitted
// radius changes with the viewpoint (a door frame, a table leg) earns a shape variance near the
// spread of its radii, and its radius then sharpens the centre much less.
TEST(FeatureMap, RadiiThatDisagreeBeyondTheirNoiseEarnAShapeVariance) {
  FeatureMap round(NoFusion()), square(NoFusion());
  round.Update({ObserveWithRadius(5.0, 0.2, 1e-4, 0.5e-4)}, {-1}, ExactPose(), Pose2());
  square.Update({ObserveWithRadius(5.0, 0.2, 1e-4, 0.5e-4)}, {-1}, ExactPose(), Pose2());
  for (int i = 0; i < 20; ++i) {
    round.Update({ObserveWithRadius(5.0, i % 2 == 0 ? 0.205 : 0.195, 1e-4, 0.5e-4)}, {0}, ExactPose(), Pose2());
    square.Update({ObserveWithRadius(5.0, i % 2 == 0 ? 0.25 : 0.15, 1e-4, 0.5e-4)}, {0}, ExactPose(), Pose2());
  }
  EXPECT_EQ(round.landmarks()[0].radius_shape_variance(), 0.0);
  EXPECT_GT(square.landmarks()[0].radius_shape_variance(), 0.5 * 0.05 * 0.05);
  const FeatureObservation probe = ObserveWithRadius(5.0, 0.3, 1e-4, 0.5e-4);
  const double round_shift = 5.0 - FeatureMap::AsObservationOf(probe, round.landmarks()[0]).center_robot.x();
  const double square_shift = 5.0 - FeatureMap::AsObservationOf(probe, square.landmarks()[0]).center_robot.x();
  EXPECT_GT(round_shift, 0.03);
  EXPECT_LT(square_shift, 0.1 * round_shift);
}

// With a floor, many sightings do not shrink a landmark's variance below it.
TEST(FeatureMap, LandmarkVarianceHasItsFloor) {
  FeatureMapOptions options = NoFusion();
  options.min_landmark_stddev_meters = 0.03;
  FeatureMap map(options);
  map.Update({Observe(5.0, 0.0, 0.01)}, {-1}, ExactPose(), Pose2());
  for (int i = 0; i < 20; ++i) map.Update({Observe(5.0, 0.0, 0.01)}, {0}, ExactPose(), Pose2());
  EXPECT_NEAR(map.landmarks()[0].covariance(0, 0), 0.03 * 0.03, 1e-12);
  EXPECT_NEAR(map.landmarks()[0].covariance(1, 1), 0.03 * 0.03, 1e-12);
}

// The pose's uncertainty enters the observation noise: an uncertain heading spreads a far
// landmark across the line of sight (σ ≈ range · σθ).
TEST(FeatureMap, PoseUncertaintyEntersTheObservationNoise) {
  FeatureMap map(NoFusion());
  PoseGaussian pose = ExactPose();
  pose.covariance(2, 2) = 0.01 * 0.01;
  map.Update({Observe(20.0, 0.0, 0.01)}, {-1}, pose, Pose2());
  const Landmark& l = map.landmarks()[0];
  EXPECT_NEAR(l.covariance(0, 0), 0.01 * 0.01, 1e-12);
  EXPECT_NEAR(l.covariance(1, 1), 0.01 * 0.01 + 0.2 * 0.2, 1e-9);
  // The floor of the pose uncertainty applies to an exact pose.
  FeatureMapOptions floored = NoFusion();
  floored.min_pose_stddev_meters = 0.02;
  FeatureMap floored_map(floored);
  floored_map.Update({Observe(20.0, 0.0, 0.01)}, {-1}, ExactPose(), Pose2());
  EXPECT_NEAR(floored_map.landmarks()[0].covariance(0, 0), 0.01 * 0.01 + 0.02 * 0.02, 1e-12);
}

// Two landmarks 0.8 m apart; the observation is closest to the right one by Mahalanobis
// distance even though the wrong one is only 0.7 m away; a far observation starts a new one.
TEST(FeatureMap, AssociationPicksTheNearestInTheGateAndEachLandmarkOnce) {
  FeatureMap map(NoFusion());
  map.Update({Observe(5.0, 0.0, 0.05), Observe(5.0, 0.8, 0.05)}, {-1, -1}, ExactPose(), Pose2());
  EXPECT_EQ(map.Associate({Observe(5.0, 0.1, 0.05)}, ExactPose()), std::vector<long>{0});
  EXPECT_EQ(map.Associate({Observe(5.0, 0.7, 0.05)}, ExactPose()), std::vector<long>{1});
  EXPECT_EQ(map.Associate({Observe(9.0, 3.0, 0.05)}, ExactPose()), std::vector<long>{-1});
  // Two observations near the same landmark: only the nearer gets it.
  EXPECT_EQ(map.Associate({Observe(5.0, 0.12, 0.05), Observe(5.0, 0.05, 0.05)}, ExactPose()),
            (std::vector<long>{-1, 0}));
  // Seen from a moved robot, the map frame is what counts.
  EXPECT_EQ(map.Associate({Observe(4.0, 0.0, 0.05)}, ExactPose(1.0, 0.0, 0.0)), std::vector<long>{0});
}

// Each pair seen together gets a scalar filter on its distance, measured in the robot frame:
// a wrong pose does not change it.
TEST(FeatureMap, RelativeFilterMeasuresDistancesIndependentOfThePose) {
  FeatureMap map(NoFusion());
  map.Update({Observe(5.0, 0.0), Observe(5.0, 2.0)}, {-1, -1}, ExactPose(), Pose2());
  EXPECT_EQ(map.pair_count(), 1u);
  const PoseGaussian wrong = ExactPose(0.3, -0.2, 0.02);
  const std::vector<long> a = map.Associate({Observe(5.0, 0.0), Observe(5.0, 2.2)}, wrong);
  ASSERT_EQ(a, (std::vector<long>{0, 1}));
  map.Update({Observe(5.0, 0.0), Observe(5.0, 2.2)}, a, wrong, Pose2());
  EXPECT_EQ(map.pair_count(), 1u);
  // Fusion of absolute estimates and the pair distance (2.1 m, the two measurements averaged).
  const double before = (map.landmarks()[1].position - map.landmarks()[0].position).norm();
  map.Fuse();
  const double after = (map.landmarks()[1].position - map.landmarks()[0].position).norm();
  EXPECT_GT(std::abs(before - 2.1), std::abs(after - 2.1));
}

// Fusion on a graph with a known solution: two landmarks with equal absolute uncertainty and a
// far more certain relative distance of 1.0 m: the least-squares answer puts them 1.0 m apart,
// moved symmetrically (the midpoint stays).
TEST(FeatureMap, FusionSolvesTheWeightedLeastSquares) {
  FeatureMap map(NoFusion());
  map.Update({Observe(0.0, 0.0), Observe(1.2, 0.0)}, {-1, -1}, ExactPose(), Pose2());
  // A second, far more precise sighting of the pair 1.0 m apart sets the pair distance to about
  // 1.0 m; the absolute estimates move too (EKF), the fusion then pulls them to that distance.
  map.Update({Observe(0.0, 0.0, 0.001), Observe(1.0, 0.0, 0.001)}, {0, 1}, ExactPose(), Pose2());
  const Eigen::Vector2d pa = map.landmarks()[0].position, pb = map.landmarks()[1].position;
  map.Fuse();
  const Eigen::Vector2d fa = map.landmarks()[0].position, fb = map.landmarks()[1].position;
  EXPECT_NEAR((fb - fa).norm(), 1.0, 0.02);
  // Symmetric information: the midpoint stays.
  EXPECT_NEAR(((fa + fb) / 2 - (pa + pb) / 2).norm(), 0.0, 1e-6);
  EXPECT_EQ(map.fusions(), 1u);
}

// A landmark in view that keeps not being seen is removed; one behind the robot, or too far to
// be detected (it subtends less than min_miss_angular_width_radians), is not.
TEST(FeatureMap, RepeatedlyMissedLandmarksAreRemoved) {
  FeatureMapOptions options = NoFusion();
  options.max_excess_misses = 3;
  FeatureMap map(options);
  map.Update({Observe(5.0, 0.0), Observe(-5.0, 0.0), Observe(25.0, 0.0)}, {-1, -1, -1}, ExactPose(), Pose2());
  for (int i = 0; i < 3; ++i) map.Update({}, {}, ExactPose(), Pose2());
  ASSERT_EQ(map.landmarks().size(), 3u);
  map.Update({}, {}, ExactPose(), Pose2());
  ASSERT_EQ(map.landmarks().size(), 2u);
  EXPECT_EQ(map.landmarks()[0].position.x(), -5.0);
  EXPECT_EQ(map.landmarks()[1].position.x(), 25.0);  // 0.2 m radius at 25 m: 0.016 rad wide
}

TEST(FeatureMap, OptionsAreValidated) {
  FeatureMapOptions options;
  options.gate_chi_square = 0.0;
  EXPECT_THROW(FeatureMap{options}, std::invalid_argument);
  EXPECT_THROW(FeatureMap(NoFusion()).Update({Observe(1, 1)}, {}, ExactPose(), Pose2()), std::invalid_argument);
}

}  // namespace
}  // namespace raslam::ramf
