#include <gtest/gtest.h>

#include <fstream>
#include <random>

#include <Eigen/Eigenvalues>

#include "raslam/io/pcd_scan.hpp"
#include "raslam/registration/icp_scan_matcher.hpp"
#include "raslam/registration/local_submap.hpp"
#include "raslam/registration/motion.hpp"
#include "test_support.hpp"

namespace raslam::registration {
namespace {

using testing::PosesNear;
using Cloud = IcpScanMatcher::Cloud;

Cloud::Ptr ToCloud(const io::Points2f& points) {
  auto cloud = std::make_shared<Cloud>();
  for (const auto& p : points) cloud->points.emplace_back(p.x(), p.y(), 0.0f);
  cloud->width = static_cast<std::uint32_t>(cloud->points.size());
  cloud->height = 1;
  return cloud;
}

Pose2 ReadMotion(const std::string& path) {
  std::ifstream in(path);
  double x, y, theta;
  in >> x >> y >> theta;
  EXPECT_TRUE(in) << "cannot read " << path;
  return {x, y, theta};
}

// Two scans of the simulated building stored as PCD files, with the true motion between them.
class IcpOnPcdFixtures : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string dir = testing::FixtureDir() + "/registration";
    first_ = ToCloud(io::ReadPcdScan(dir + "/scan_first.pcd"));
    second_ = ToCloud(io::ReadPcdScan(dir + "/scan_second.pcd"));
    truth_ = ReadMotion(dir + "/first_from_second.txt");
  }
  Cloud::Ptr first_, second_;
  Pose2 truth_;
};

TEST_F(IcpOnPcdFixtures, RecoversKnownMotionFromIdentityGuess) {
  IcpScanMatcher matcher;
  matcher.setInputTarget(first_);
  const MatchResult result = matcher.Match(second_, Pose2());
  ASSERT_TRUE(result.accepted) << result.failure;
  EXPECT_TRUE(PosesNear(truth_, result.target_from_source, 0.02, 0.005));
  EXPECT_GT(result.inlier_fraction, 0.8);
  EXPECT_GT(result.iterations, 0);
}

TEST_F(IcpOnPcdFixtures, RecoversKnownMotionFromPerturbedGuess) {
  IcpScanMatcher matcher;
  matcher.setInputTarget(first_);
  const Pose2 guess = truth_ * Pose2(0.15, -0.1, 0.05);
  const MatchResult result = matcher.Match(second_, guess);
  ASSERT_TRUE(result.accepted) << result.failure;
  EXPECT_TRUE(PosesNear(truth_, result.target_from_source, 0.02, 0.005));
}

// From a guess 0.9 m off, the coarse gate (1 m) brings the scan onto the truth; MatchNear has
// only the fine gate (0.3 m) and does not get there: it is for a guess already trusted. (From
// 0.6 m off the fine gate alone still walks there, over its iterations.)
TEST_F(IcpOnPcdFixtures, MatchNearHasOnlyTheFineGate) {
  IcpScanMatcher matcher;
  matcher.setInputTarget(first_);
  const Pose2 guess = truth_ * Pose2(0.9, 0.0, 0.0);
  const MatchResult wide = matcher.Match(second_, guess);
  ASSERT_TRUE(wide.accepted) << wide.failure;
  EXPECT_TRUE(PosesNear(truth_, wide.target_from_source, 0.02, 0.005));
  const MatchResult near = matcher.MatchNear(second_, guess);
  EXPECT_FALSE(near.accepted && PosesNear(truth_, near.target_from_source, 0.05, 0.02));
  // From the truth both agree.
  const MatchResult from_truth = matcher.MatchNear(second_, truth_);
  ASSERT_TRUE(from_truth.accepted) << from_truth.failure;
  EXPECT_TRUE(PosesNear(truth_, from_truth.target_from_source, 0.02, 0.005));
}

TEST_F(IcpOnPcdFixtures, CovarianceIsSmallAndPositiveDefinite) {
  IcpScanMatcher matcher;
  matcher.setInputTarget(first_);
  const MatchResult result = matcher.Match(second_, Pose2());
  ASSERT_TRUE(result.accepted);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(result.covariance);
  EXPECT_GT(eigen.eigenvalues().minCoeff(), 0.0);
  EXPECT_LT(std::sqrt(result.covariance(0, 0)), 0.05);
  EXPECT_LT(std::sqrt(result.covariance(2, 2)), 0.02);
}

TEST(IcpScanMatcher, TooFewPointsFallsBackToTheGuess) {
  IcpScanMatcher matcher;
  auto target = std::make_shared<Cloud>();
  for (int i = 0; i < 100; ++i) target->points.emplace_back(0.05f * i, 1.0f, 0.0f);
  matcher.setInputTarget(target);
  auto source = std::make_shared<Cloud>();
  for (int i = 0; i < 5; ++i) source->points.emplace_back(0.05f * i, 1.0f, 0.0f);
  const Pose2 guess(0.1, 0.2, 0.3);
  const MatchResult result = matcher.Match(source, guess);
  EXPECT_FALSE(result.accepted);
  EXPECT_EQ(result.failure, "too few points");
  EXPECT_TRUE(PosesNear(guess, result.target_from_source, 0.0, 0.0));
}

TEST(IcpScanMatcher, DisjointScansAreRejected) {
  IcpScanMatcher matcher;
  auto target = std::make_shared<Cloud>();
  for (int i = 0; i < 100; ++i) target->points.emplace_back(0.05f * i, 1.0f, 0.0f);
  matcher.setInputTarget(target);
  auto source = std::make_shared<Cloud>();
  for (int i = 0; i < 100; ++i) source->points.emplace_back(20.0f, 0.05f * i, 0.0f);
  const MatchResult result = matcher.Match(source, Pose2());
  EXPECT_FALSE(result.accepted);
  EXPECT_FALSE(result.failure.empty());
}

// Two long parallel walls: the scan fixes the cross-corridor position and the heading, not the
// position along the corridor, so the covariance is a long ellipse along x.
TEST(IcpScanMatcher, CorridorGivesLongEllipseAlongItsAxis) {
  std::mt19937 rng(1);
  std::normal_distribution<float> noise(0.0f, 0.002f);
  auto target = std::make_shared<Cloud>(), source = std::make_shared<Cloud>();
  for (int i = -200; i <= 200; ++i) {
    const float x = 0.05f * i;
    target->points.emplace_back(x, 1.2f + noise(rng), 0.0f);
    target->points.emplace_back(x, -1.2f + noise(rng), 0.0f);
    source->points.emplace_back(x + 0.025f, 1.2f + noise(rng), 0.0f);
    source->points.emplace_back(x + 0.025f, -1.2f + noise(rng), 0.0f);
  }
  target->width = static_cast<std::uint32_t>(target->size());
  target->height = 1;
  source->width = static_cast<std::uint32_t>(source->size());
  source->height = 1;
  IcpScanMatcher matcher;
  matcher.setInputTarget(target);
  const MatchResult result = matcher.Match(source, Pose2());
  ASSERT_TRUE(result.accepted) << result.failure;
  EXPECT_NEAR(result.target_from_source.y(), 0.0, 0.01);
  EXPECT_GT(result.covariance(0, 0), 10.0 * result.covariance(1, 1))
      << "covariance\n"
      << result.covariance << "\nat " << ::testing::PrintToString(result.target_from_source);
}

// A 180-beam laser (1 degree apart, 30 m range, 1 cm noise) at x = x0 in a bare corridor 2 m
// wide; with `end_wall_meters` > 0 a wall closes the corridor there. The points are in the
// corridor's frame when `corridor_frame`, else in the laser's.
Cloud::Ptr CorridorScan(double x0, double end_wall_meters, unsigned seed, bool corridor_frame) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.01);
  auto cloud = std::make_shared<Cloud>();
  for (int beam = 0; beam < 180; ++beam) {
    const double a = -M_PI / 2.0 + (beam + 0.5) * M_PI / 180.0;
    double range = 1.0 / std::abs(std::sin(a));
    if (end_wall_meters > 0.0 && std::cos(a) > 0.0) range = std::min(range, (end_wall_meters - x0) / std::cos(a));
    if (range > 30.0) continue;
    range += noise(rng);
    const double x = range * std::cos(a) + (corridor_frame ? x0 : 0.0);
    cloud->points.emplace_back(static_cast<float>(x), static_cast<float>(range * std::sin(a)), 0.0f);
  }
  cloud->width = static_cast<std::uint32_t>(cloud->size());
  cloud->height = 1;
  return cloud;
}

// Two keyframes of a corridor, 1 m apart, as the local submap holds them.
Cloud::Ptr CorridorSubmap(double end_wall_meters) {
  const Cloud::Ptr submap = CorridorScan(0.0, end_wall_meters, 1, true);
  const Cloud::Ptr second = CorridorScan(1.0, end_wall_meters, 2, true);
  submap->points.insert(submap->points.end(), second->points.begin(), second->points.end());
  submap->width = static_cast<std::uint32_t>(submap->size());
  return submap;
}

// In a bare corridor every scan's beams hit the walls at the same distances ahead, and ICP
// pulls a scan taken 0.5 m past the newest keyframe onto one fixed place whatever the guess
// (the slide that stalled a simulated robot without odometry). With
// weak_axis_keeps_guess_anisotropy the exact guess stands along the axis, while a corridor closed
// by a wall 5 m ahead still pulls a guess 0.1 m off onto the truth.
TEST(IcpScanMatcher, WeakAxisKeepsTheGuessInABareCorridor) {
  const Cloud::Ptr bare = CorridorSubmap(0.0);
  const Cloud::Ptr scan = CorridorScan(1.5, 0.0, 3, false);
  IcpScanMatcher sliding;
  sliding.setInputTarget(bare);
  const MatchResult slid = sliding.Match(scan, Pose2(1.5, 0.0, 0.0));
  ASSERT_TRUE(slid.accepted) << slid.failure;
  EXPECT_GT(std::abs(slid.target_from_source.x() - 1.5), 0.1) << "the slide this option is for did not happen";

  IcpOptions options;
  options.weak_axis_keeps_guess_anisotropy = 10.0;
  IcpScanMatcher keeping(options);
  keeping.setInputTarget(bare);
  const MatchResult kept = keeping.Match(scan, Pose2(1.5, 0.0, 0.0));
  ASSERT_TRUE(kept.accepted) << kept.failure;
  EXPECT_NEAR(kept.target_from_source.x(), 1.5, 0.005);
  EXPECT_NEAR(kept.target_from_source.y(), 0.0, 0.01);

  keeping.setInputTarget(CorridorSubmap(5.0));
  const MatchResult closed = keeping.Match(CorridorScan(1.5, 5.0, 4, false), Pose2(1.6, 0.0, 0.0));
  ASSERT_TRUE(closed.accepted) << closed.failure;
  EXPECT_NEAR(closed.target_from_source.x(), 1.5, 0.02);
}

// A corridor with a person 3 m ahead who walked on as far as the robot drove: the scan looks
// the same, and the match says the robot stood still. Against the odometry's 0.1 m forward only
// the person's points tell the two apart; against 0.1 m sideways, the walls do.
TEST(IcpScanMatcher, DiscriminateNamesThePointsThatTellTwoPosesApart) {
  auto scene = std::make_shared<Cloud>();
  for (int i = -200; i <= 200; ++i) {
    scene->points.emplace_back(0.05f * i, 1.2f, 0.0f);
    scene->points.emplace_back(0.05f * i, -1.2f, 0.0f);
  }
  std::size_t person_points = 0;
  for (int k = 0; k <= 20; ++k) {  // the near half of a 0.25 m circle, centred at (3.25, 0)
    const double a = M_PI / 2.0 + M_PI * k / 20.0;
    scene->points.emplace_back(static_cast<float>(3.25 + 0.25 * std::cos(a)), static_cast<float>(0.25 * std::sin(a)),
                               0.0f);
    ++person_points;
  }
  scene->width = static_cast<std::uint32_t>(scene->size());
  scene->height = 1;
  IcpScanMatcher matcher;
  matcher.setInputTarget(scene);
  const MatchResult result = matcher.Match(scene, Pose2());
  ASSERT_TRUE(result.accepted) << result.failure;
  const Discrimination forward = matcher.Discriminate(*scene, result.target_from_source, Pose2(0.1, 0.0, 0.0), 0.05);
  const Discrimination sideways = matcher.Discriminate(*scene, result.target_from_source, Pose2(0.0, 0.1, 0.0), 0.05);
  EXPECT_GT(forward.fraction, 0.0);
  EXPECT_LE(forward.fraction, static_cast<double>(person_points) / static_cast<double>(scene->size()));
  EXPECT_LE(forward.extent_meters, 0.6);  // the person's near half-circle, 0.5 m across
  EXPECT_GT(sideways.fraction, 0.9);
  EXPECT_GT(sideways.extent_meters, 15.0);  // the walls, 20 m long
}

TEST(Motion, MahalanobisSquaredOfTwoEstimatesWrapsTheHeading) {
  PoseGaussian a, b;
  a.mean = Pose2(0.1, 0.0, M_PI - 0.01);
  b.mean = Pose2(0.0, 0.0, -M_PI + 0.01);
  a.covariance = b.covariance = Eigen::Vector3d(0.005, 0.005, 0.0002).asDiagonal();
  // (0.1² / 0.01) + (0.02² / 0.0004) = 1 + 1
  EXPECT_NEAR(MahalanobisSquared(a, b), 2.0, 1e-9);
}

TEST(IcpScanMatcher, InvalidOptionIsNamed) {
  IcpOptions options;
  options.max_iterations = 0;
  try {
    IcpScanMatcher matcher(options);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("max_iterations"), std::string::npos) << e.what();
  }
}

TEST(LocalSubmap, KeepsOnlyScansThatMovedEnoughAndDropsTheOldest) {
  LocalSubmapOptions options;
  options.max_scans = 2;
  options.min_translation_meters = 0.5;
  LocalSubmap submap(options);
  const LocalSubmap::Points points = {Eigen::Vector2f(1.0f, 0.0f)};
  EXPECT_TRUE(submap.Offer(points, Pose2(0.0, 0.0, 0.0)));
  EXPECT_FALSE(submap.Offer(points, Pose2(0.1, 0.0, 0.0)));
  EXPECT_TRUE(submap.Offer(points, Pose2(1.0, 0.0, 0.0)));
  EXPECT_TRUE(submap.Offer(points, Pose2(2.0, 0.0, M_PI / 2.0)));
  ASSERT_EQ(submap.cloud()->size(), 2u);
  // The points are in the map frame: (1,0) seen from x=1 and from x=2 turned left.
  EXPECT_NEAR(submap.cloud()->points[0].x, 2.0f, 1e-6f);
  EXPECT_NEAR(submap.cloud()->points[1].x, 2.0f, 1e-6f);
  EXPECT_NEAR(submap.cloud()->points[1].y, 1.0f, 1e-6f);
  EXPECT_EQ(submap.version(), 3u);
}

TEST(Motion, OdometryIncrementIsTheRelativePoseWithGrowingNoise) {
  OdometryNoiseOptions noise;
  const Pose2 a(1.0, 2.0, 0.5), b = a * Pose2(0.4, 0.0, 0.1);
  const PoseGaussian short_step = OdometryIncrement(a, b, noise);
  const PoseGaussian long_step = OdometryIncrement(a, a * Pose2(2.0, 0.0, 0.1), noise);
  EXPECT_TRUE(PosesNear(Pose2(0.4, 0.0, 0.1), short_step.mean, 1e-12, 1e-12));
  EXPECT_GT(long_step.covariance(0, 0), short_step.covariance(0, 0));
  // 0.1 m/m * 0.4 m + 0.02 m/rad * 0.1 rad = 0.042 m
  EXPECT_NEAR(std::sqrt(short_step.covariance(0, 0)), 0.042, 1e-12);
}

TEST(Motion, FusionOfEqualUncertaintiesAveragesAndHalvesTheCovariance) {
  PoseGaussian a{Pose2(1.0, 0.0, 0.1), Eigen::Matrix3d::Identity() * 0.04};
  PoseGaussian b{Pose2(1.2, 0.2, 0.3), Eigen::Matrix3d::Identity() * 0.04};
  const PoseGaussian fused = FuseIndependent(a, b);
  EXPECT_TRUE(PosesNear(Pose2(1.1, 0.1, 0.2), fused.mean, 1e-12, 1e-12));
  EXPECT_TRUE(fused.covariance.isApprox(Eigen::Matrix3d::Identity() * 0.02, 1e-12));
}

TEST(Motion, FusionFollowsTheConfidentEstimateAcrossTheAngleWrap) {
  PoseGaussian a{Pose2(0.0, 0.0, M_PI - 0.01), Eigen::Matrix3d::Identity() * 1e-4};
  PoseGaussian b{Pose2(0.0, 0.0, -M_PI + 0.01), Eigen::Matrix3d::Identity() * 1.0};
  const PoseGaussian fused = FuseIndependent(a, b);
  // The two headings are 0.02 rad apart across ±π; the fused one stays near a's.
  EXPECT_NEAR(NormalizeAngle(fused.mean.theta() - (M_PI - 0.01)), 0.0, 1e-3);
}

}  // namespace
}  // namespace raslam::registration
