#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <pcl/io/pcd_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <Eigen/Cholesky>

#include "raslam/features/tree_extractor.hpp"
#include "raslam/sim/world.hpp"
#include "test_support.hpp"

namespace raslam::features {
namespace {

using Cloud = TreeExtractor::Cloud;

constexpr double kDegree = M_PI / 180.0;

struct TrueTrunk {
  Eigen::Vector2d center;
  double radius_meters = 0.0;
};

// A fixture under tests/data/features: one point per beam, NaN where the beam saw nothing.
Cloud::Ptr LoadFixture(const std::string& name) {
  const std::string path = testing::FixtureDir() + "/features/" + name + ".pcd";
  auto cloud = std::make_shared<Cloud>();
  EXPECT_EQ(pcl::io::loadPCDFile(path, *cloud), 0) << "cannot read " << path;
  return cloud;
}

std::vector<TrueTrunk> TrueTrunks(const std::string& fixture) {
  const std::string path = testing::FixtureDir() + "/features/trunks.txt";
  std::ifstream in(path);
  EXPECT_TRUE(in) << "cannot read " << path;
  std::vector<TrueTrunk> trunks;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    std::string name;
    TrueTrunk trunk;
    fields >> name >> trunk.center.x() >> trunk.center.y() >> trunk.radius_meters;
    EXPECT_TRUE(fields) << "bad line in " << path << ": " << line;
    if (name == fixture) trunks.push_back(trunk);
  }
  return trunks;
}

std::string Describe(const std::vector<SegmentReport>& segments, const Cloud& cloud) {
  std::ostringstream out;
  for (const SegmentReport& s : segments) {
    const auto& first = cloud[s.first_index];
    const auto& last = cloud[s.last_index];
    out << "  [" << s.first_index << ", " << s.last_index << "] " << s.point_count << " points (" << first.x << ", "
        << first.y << ") .. (" << last.x << ", " << last.y << "): " << ToString(s.verdict) << "\n";
  }
  return out.str();
}

// The verdicts that come only after a circle was fitted.
bool ReachedTheFit(SegmentVerdict verdict) {
  return verdict != SegmentVerdict::kTooFewPoints && verdict != SegmentVerdict::kTooManyPoints &&
         verdict != SegmentVerdict::kTooNarrow && verdict != SegmentVerdict::kTooWide;
}

// The segments whose points all lie within `radius` of `where`.
std::vector<SegmentReport> SegmentsNear(const std::vector<SegmentReport>& segments, const Cloud& cloud,
                                        const Eigen::Vector2d& where, double radius) {
  std::vector<SegmentReport> near;
  for (const SegmentReport& s : segments) {
    bool all = true;
    for (std::size_t i = s.first_index; i <= s.last_index && all; ++i) {
      if (!std::isfinite(cloud[i].x)) continue;
      all = (Eigen::Vector2d(cloud[i].x, cloud[i].y) - where).norm() <= radius;
    }
    if (all) near.push_back(s);
  }
  return near;
}

const FeatureObservation* Nearest(const std::vector<FeatureObservation>& trees, const Eigen::Vector2d& center) {
  const FeatureObservation* nearest = nullptr;
  for (const FeatureObservation& tree : trees) {
    if (nearest == nullptr || (tree.center_robot - center).norm() < (nearest->center_robot - center).norm()) {
      nearest = &tree;
    }
  }
  return nearest;
}

double Mahalanobis2(const Eigen::Vector2d& error, const Eigen::Matrix2d& covariance) {
  return error.dot(covariance.ldlt().solve(error));
}

// A scan of `world` from the origin along +x: `beams` beams of `increment` from -90°; each
// range gets Gaussian noise, and each beam is cast `bearing_stddev_radians` off its nominal
// angle at random (the scan reports the nominal angle). Beams that hit nothing read 50 m.
LaserScan SimulateScan(const sim::World& world, int beams, double increment_radians, double range_stddev_meters,
                       double bearing_stddev_radians, std::mt19937& rng) {
  std::normal_distribution<double> range_noise(0.0, range_stddev_meters);
  std::normal_distribution<double> bearing_noise(0.0, bearing_stddev_radians);
  LaserScan scan;
  scan.angle_min_radians = -M_PI / 2.0;
  scan.angle_increment_radians = increment_radians;
  scan.no_return_range_meters = 50.0;
  for (int i = 0; i < beams; ++i) {
    const double angle = scan.angle_min_radians + i * increment_radians;
    const double jitter = bearing_stddev_radians > 0.0 ? bearing_noise(rng) : 0.0;
    const auto range = world.CastRay(Eigen::Vector2d::Zero(), angle + jitter, 30.0);
    const double noise = range_stddev_meters > 0.0 ? range_noise(rng) : 0.0;
    scan.ranges_meters.push_back(range ? static_cast<float>(*range + noise) : 50.0f);
  }
  return scan;
}

// The scan as a cloud, one point per beam, NaN for a no-return.
Cloud::Ptr ToCloud(const LaserScan& scan) {
  auto cloud = std::make_shared<Cloud>();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (std::size_t i = 0; i < scan.ranges_meters.size(); ++i) {
    const double r = scan.ranges_meters[i];
    const double angle = scan.angle_min_radians + i * scan.angle_increment_radians;
    if (r >= scan.no_return_range_meters) {
      cloud->push_back(pcl::PointXYZ(nan, nan, nan));
    } else {
      cloud->push_back(
          pcl::PointXYZ(static_cast<float>(r * std::cos(angle)), static_cast<float>(r * std::sin(angle)), 0.0f));
    }
  }
  cloud->is_dense = false;
  return cloud;
}

// One trunk, and a wall 12 m ahead behind it.
sim::World OneTrunk(const Eigen::Vector2d& center, double radius) {
  sim::World world;
  world.pillars.push_back({center, radius});
  world.walls.push_back({{12.0, -20.0}, {12.0, 20.0}});
  return world;
}

// ---------------------------------------------------------------------------------------------
// Fixtures, at 180 beams of 1° and 361 beams of 0.5°.

class TreeExtractorOnFixtures : public ::testing::TestWithParam<int> {
 protected:
  std::string Name(const std::string& scene) const { return scene + "_" + std::to_string(GetParam()); }
  // Runs the default extractor on a fixture; keeps the cloud and the segment reports.
  std::vector<FeatureObservation> Run(const std::string& scene, const TreeExtractorOptions& options = {}) {
    cloud_ = LoadFixture(Name(scene));
    TreeExtractor extractor(options);
    extractor.setInputCloud(cloud_);
    std::vector<FeatureObservation> trees;
    extractor.compute(trees);
    segments_ = extractor.segments();
    return trees;
  }
  Cloud::Ptr cloud_;
  std::vector<SegmentReport> segments_;
};

TEST_P(TreeExtractorOnFixtures, FindsEachTrunkWithinTwoCentimetres) {
  const std::vector<FeatureObservation> trees = Run("trunks");
  const std::vector<TrueTrunk> truth = TrueTrunks(Name("trunks"));
  ASSERT_EQ(truth.size(), 3u);
  ASSERT_EQ(trees.size(), truth.size()) << Describe(segments_, *cloud_);
  for (const TrueTrunk& trunk : truth) {
    const FeatureObservation* tree = Nearest(trees, trunk.center);
    ASSERT_NE(tree, nullptr);
    const Eigen::Vector2d error = tree->center_robot - trunk.center;
    const double radius_error = tree->radius_meters - trunk.radius_meters;
    std::printf(
        "[ measured ] %s trunk r=%.2f at %.1f m: radius error %+.4f m, centre error %.4f m "
        "(Mahalanobis %.2f, stddev x %.4f y %.4f)\n",
        Name("trunks").c_str(), trunk.radius_meters, trunk.center.norm(), radius_error, error.norm(),
        std::sqrt(Mahalanobis2(error, tree->covariance)), std::sqrt(tree->covariance(0, 0)),
        std::sqrt(tree->covariance(1, 1)));
    EXPECT_LT(std::abs(radius_error), 0.02) << "trunk at " << trunk.center.transpose();
    EXPECT_LT(error.norm(), 0.03) << "trunk at " << trunk.center.transpose();
    // A 99.9 % gate of the centre's reported covariance.
    EXPECT_LT(Mahalanobis2(error, tree->covariance), 13.8) << "trunk at " << trunk.center.transpose();
    EXPECT_NEAR(tree->range_meters, tree->center_robot.norm(), 1e-9);
    EXPECT_NEAR(tree->bearing_radians, std::atan2(tree->center_robot.y(), tree->center_robot.x()), 1e-9);
  }
}

TEST_P(TreeExtractorOnFixtures, FlatWallAndBoardsAreNoTrees) {
  const std::vector<FeatureObservation> trees = Run("wall");
  EXPECT_TRUE(trees.empty()) << Describe(segments_, *cloud_);
  // The two boards pass the size gates, so it is the fit that rejects them.
  const auto facing = SegmentsNear(segments_, *cloud_, {2.0, 1.3}, 0.35);
  const auto turned = SegmentsNear(segments_, *cloud_, {2.2, -1.2}, 0.3);
  ASSERT_EQ(facing.size(), 1u) << Describe(segments_, *cloud_);
  ASSERT_EQ(turned.size(), 1u) << Describe(segments_, *cloud_);
  for (const SegmentReport& board : {facing[0], turned[0]}) {
    EXPECT_TRUE(board.verdict == SegmentVerdict::kStraight || board.verdict == SegmentVerdict::kRadiusOutOfBounds)
        << ToString(board.verdict);
  }
}

TEST_P(TreeExtractorOnFixtures, CornersAreNoTrees) {
  const std::vector<FeatureObservation> trees = Run("corner");
  EXPECT_TRUE(trees.empty()) << Describe(segments_, *cloud_);
  const auto box = SegmentsNear(segments_, *cloud_, {2.5, -1.0}, 0.45);
  ASSERT_EQ(box.size(), 1u) << Describe(segments_, *cloud_);
  EXPECT_TRUE(ReachedTheFit(box[0].verdict)) << ToString(box[0].verdict);
}

TEST_P(TreeExtractorOnFixtures, DoorwayIsNoTree) {
  const std::vector<FeatureObservation> trees = Run("doorway");
  EXPECT_TRUE(trees.empty()) << Describe(segments_, *cloud_);
  // The next room's wall, seen through the door, is narrow enough to be fitted.
  const auto through_door = SegmentsNear(segments_, *cloud_, {5.15, 0.65}, 0.7);
  ASSERT_EQ(through_door.size(), 1u) << Describe(segments_, *cloud_);
  EXPECT_TRUE(ReachedTheFit(through_door[0].verdict)) << ToString(through_door[0].verdict);
}

TEST_P(TreeExtractorOnFixtures, ConcaveShellIsRejectedAsConcave) {
  const std::vector<FeatureObservation> trees = Run("concave_shell");
  EXPECT_TRUE(trees.empty()) << Describe(segments_, *cloud_);
  const Eigen::Vector2d center(3.0 * std::cos(10.0 * kDegree), 3.0 * std::sin(10.0 * kDegree));
  const auto shell = SegmentsNear(segments_, *cloud_, center, 0.45);
  ASSERT_EQ(shell.size(), 1u) << Describe(segments_, *cloud_);
  EXPECT_EQ(shell[0].verdict, SegmentVerdict::kConcave) << ToString(shell[0].verdict);
}

TEST_P(TreeExtractorOnFixtures, InsideOfRoundRoomIsRejectedAsConcave) {
  EXPECT_TRUE(Run("round_room").empty()) << Describe(segments_, *cloud_);
  // With the size gates opened up, the concavity check alone must reject the room's wall.
  TreeExtractorOptions options;
  options.max_points = 1000;
  options.max_width_meters = 10.0;
  options.max_radius_meters = 5.0;
  EXPECT_TRUE(Run("round_room", options).empty()) << Describe(segments_, *cloud_);
  ASSERT_EQ(segments_.size(), 1u) << Describe(segments_, *cloud_);
  EXPECT_EQ(segments_[0].verdict, SegmentVerdict::kConcave) << ToString(segments_[0].verdict);
}

INSTANTIATE_TEST_SUITE_P(Beams, TreeExtractorOnFixtures, ::testing::Values(180, 361),
                         [](const ::testing::TestParamInfo<int>& info) {
                           return std::to_string(info.param) + "Beams";
                         });

// ---------------------------------------------------------------------------------------------
// Scans simulated in the test, at 180 beams of 1° and 361 beams of 0.5°.

struct Resolution {
  int beams;
  double increment_radians;
};

void PrintTo(const Resolution& resolution, std::ostream* os) {
  *os << resolution.beams << " beams of " << resolution.increment_radians / kDegree << "°";
}

class TreeExtractorOnSimulatedScans : public ::testing::TestWithParam<Resolution> {
 protected:
  LaserScan Simulate(const sim::World& world, double range_stddev_meters, double bearing_stddev_radians,
                     std::mt19937& rng) const {
    return SimulateScan(world, GetParam().beams, GetParam().increment_radians, range_stddev_meters,
                        bearing_stddev_radians, rng);
  }
};

// Many noisy scans of one trunk, with range noise alone and with bearing noise as well: the
// estimate is accurate on average, and its reported covariance covers the spread of the centre
// (mean squared Mahalanobis distance near 2, the dimension, or below where the residual
// inflation makes it conservative).
TEST_P(TreeExtractorOnSimulatedScans, CovarianceCoversTheSpreadOfTheCentre) {
  const Eigen::Vector2d center(5.0 * std::cos(15.0 * kDegree), 5.0 * std::sin(15.0 * kDegree));
  const double radius = 0.2;
  const sim::World world = OneTrunk(center, radius);
  for (const double bearing_stddev : {0.0, 0.00175}) {
    TreeExtractorOptions options;
    options.range_stddev_meters = 0.01;
    options.bearing_stddev_radians = bearing_stddev;
    const TreeExtractor extractor(options);
    std::mt19937 rng(7);
    const int kScans = 400;
    int found = 0;
    double radius_sum = 0.0, radius_squares = 0.0, center_squares = 0.0, nees_sum = 0.0;
    double given_squares = 0.0, given_nees_sum = 0.0;  // the centre given the true radius
    for (int k = 0; k < kScans; ++k) {
      const std::vector<FeatureObservation> trees =
          extractor.Extract(Simulate(world, options.range_stddev_meters, bearing_stddev, rng));
      const FeatureObservation* tree = Nearest(trees, center);
      if (tree == nullptr || (tree->center_robot - center).norm() > 0.2) continue;
      ++found;
      const double radius_error = tree->radius_meters - radius;
      const Eigen::Vector2d error = tree->center_robot - center;
      radius_sum += radius_error;
      radius_squares += radius_error * radius_error;
      center_squares += error.squaredNorm();
      nees_sum += Mahalanobis2(error, tree->covariance);
      const FeatureObservation given = GivenRadius(*tree, radius, 0.0);
      given_squares += (given.center_robot - center).squaredNorm();
      given_nees_sum += Mahalanobis2(given.center_robot - center, given.covariance);
    }
    const double bias = radius_sum / found, radius_rms = std::sqrt(radius_squares / found);
    const double center_rms = std::sqrt(center_squares / found), nees = nees_sum / found;
    const double given_rms = std::sqrt(given_squares / found), given_nees = given_nees_sum / found;
    std::printf(
        "[ measured ] %d beams, trunk r=0.2 at 5 m, range noise 1 cm, bearing noise %.2f "
        "deg, %d scans: found %d, radius bias %+.4f m RMS %.4f m, centre RMS %.4f m, "
        "mean squared Mahalanobis %.2f; given the radius: centre RMS %.4f m, %.2f\n",
        GetParam().beams, bearing_stddev / kDegree, kScans, found, bias, radius_rms, center_rms, nees, given_rms,
        given_nees);
    // Given the radius (a landmark's, averaged over many sightings) the centre is much sharper,
    // and its conditional covariance still covers the spread.
    EXPECT_LT(given_rms, 0.6 * center_rms) << "bearing noise " << bearing_stddev;
    EXPECT_GT(given_nees, 1.0) << "bearing noise " << bearing_stddev;
    EXPECT_LT(given_nees, 2.6) << "bearing noise " << bearing_stddev;
    EXPECT_GE(found, 0.95 * kScans) << "bearing noise " << bearing_stddev;
    EXPECT_LT(std::abs(bias), 0.005) << "bearing noise " << bearing_stddev;
    EXPECT_LT(radius_rms, 0.02) << "bearing noise " << bearing_stddev;
    EXPECT_LT(center_rms, 0.03) << "bearing noise " << bearing_stddev;
    EXPECT_GT(nees, 1.0) << "bearing noise " << bearing_stddev;
    EXPECT_LT(nees, 2.6) << "bearing noise " << bearing_stddev;
  }
}

// The reported covariance is the noise of every point propagated through the fit. Without noise
// (no residual to inflate it) it must equal the propagation by numeric derivatives of the centre
// with respect to each point's range and bearing.
TEST_P(TreeExtractorOnSimulatedScans, CovarianceMatchesNumericPropagation) {
  const Eigen::Vector2d center(4.0 * std::cos(-20.0 * kDegree), 4.0 * std::sin(-20.0 * kDegree));
  const sim::World world = OneTrunk(center, 0.3);
  std::mt19937 rng(1);
  const Cloud::Ptr cloud = ToCloud(Simulate(world, 0.0, 0.0, rng));
  TreeExtractorOptions options;
  options.bearing_stddev_radians = 0.003;
  TreeExtractor extractor(options);
  const auto center_of = [&](const Cloud::Ptr& input) {
    extractor.setInputCloud(input);
    std::vector<FeatureObservation> trees;
    extractor.compute(trees);
    EXPECT_EQ(trees.size(), 1u);
    return trees.empty() ? Eigen::Vector2d(0.0, 0.0) : trees[0].center_robot;
  };
  extractor.setInputCloud(cloud);
  std::vector<FeatureObservation> trees;
  extractor.compute(trees);
  ASSERT_EQ(trees.size(), 1u) << Describe(extractor.segments(), *cloud);
  const Eigen::Matrix2d reported = trees[0].covariance;

  const double step = 1e-3;  // metres along and across the beam
  Eigen::Matrix2d numeric = Eigen::Matrix2d::Zero();
  int perturbed = 0;
  for (std::size_t i = 0; i < cloud->size(); ++i) {
    const Eigen::Vector2d p((*cloud)[i].x, (*cloud)[i].y);
    if (!p.allFinite() || (p - center).norm() > 0.5) continue;
    ++perturbed;
    const Eigen::Vector2d along = p.normalized(), across(-along.y(), along.x());
    for (const bool range_direction : {true, false}) {
      const Eigen::Vector2d direction = range_direction ? along : across;
      Eigen::Vector2d moved[2];
      for (const int sign : {0, 1}) {
        auto copy = std::make_shared<Cloud>(*cloud);
        const Eigen::Vector2d q = p + (sign == 0 ? step : -step) * direction;
        (*copy)[i].x = static_cast<float>(q.x());
        (*copy)[i].y = static_cast<float>(q.y());
        moved[sign] = center_of(copy);
      }
      // d centre / d range, or d centre / d bearing = (d centre / d across) * range.
      const Eigen::Vector2d derivative = (moved[0] - moved[1]) / (2.0 * step) * (range_direction ? 1.0 : p.norm());
      const double stddev = range_direction ? options.range_stddev_meters : options.bearing_stddev_radians;
      numeric += stddev * stddev * derivative * derivative.transpose();
    }
  }
  ASSERT_GE(perturbed, 8);
  EXPECT_LT((reported - numeric).norm(), 0.02 * numeric.norm()) << "reported\n" << reported << "\nnumeric\n" << numeric;
}

TEST_P(TreeExtractorOnSimulatedScans, ExtractAndComputeAgree) {
  const sim::World world = OneTrunk({4.0, 0.5}, 0.25);
  std::mt19937 rng(3);
  const LaserScan scan = Simulate(world, 0.01, 0.0, rng);
  TreeExtractor extractor;
  const std::vector<FeatureObservation> from_scan = extractor.Extract(scan);
  extractor.setInputCloud(ToCloud(scan));
  std::vector<FeatureObservation> from_cloud;
  extractor.compute(from_cloud);
  ASSERT_EQ(from_scan.size(), 1u);
  ASSERT_EQ(from_cloud.size(), 1u);
  EXPECT_EQ(from_scan[0].center_robot, from_cloud[0].center_robot);
  EXPECT_EQ(from_scan[0].radius_meters, from_cloud[0].radius_meters);
  EXPECT_EQ(from_scan[0].covariance, from_cloud[0].covariance);
}

// Two trunks side by side at the same range with one beam between them that sees nothing: the
// no-return separates them. Without it (a cloud that drops such beams) the two merge into one
// segment that is no circle.
TEST_P(TreeExtractorOnSimulatedScans, NoReturnBeamSeparatesTwoTrunks) {
  const double range = 5.0, radius = 0.2;
  const double half_width = std::asin(radius / range) + 0.6 * GetParam().increment_radians;
  sim::World world;
  for (const double bearing : {-half_width, half_width}) {
    const Eigen::Vector2d direction(std::cos(bearing), std::sin(bearing));
    world.pillars.push_back({range * direction, radius});
  }
  std::mt19937 rng(5);
  const LaserScan scan = Simulate(world, 0.01, 0.0, rng);
  const std::size_t middle = static_cast<std::size_t>(GetParam().beams / 2);
  ASSERT_GE(scan.ranges_meters[middle], scan.no_return_range_meters);
  ASSERT_LT(scan.ranges_meters[middle - 1], 6.0f);
  ASSERT_LT(scan.ranges_meters[middle + 1], 6.0f);

  TreeExtractor extractor;
  const std::vector<FeatureObservation> trees = extractor.Extract(scan);
  ASSERT_EQ(trees.size(), 2u);
  for (const FeatureObservation& tree : trees) EXPECT_NEAR(tree.radius_meters, radius, 0.02);

  auto compact = std::make_shared<Cloud>();
  const Cloud::Ptr cloud = ToCloud(scan);  // named: the loop must not range over a temporary's target
  for (const auto& point : *cloud) {
    if (std::isfinite(point.x)) compact->push_back(point);
  }
  extractor.setInputCloud(compact);
  std::vector<FeatureObservation> merged;
  extractor.compute(merged);
  EXPECT_TRUE(merged.empty()) << Describe(extractor.segments(), *compact);
}

// A failed reading (0 m) inside a trunk is skipped: the trunk is still one segment and found.
TEST_P(TreeExtractorOnSimulatedScans, FailedReadingInsideTrunkIsSkipped) {
  const Eigen::Vector2d center(4.0, 0.0);
  const sim::World world = OneTrunk(center, 0.3);
  std::mt19937 rng(9);
  LaserScan scan = Simulate(world, 0.01, 0.0, rng);
  const std::size_t middle = static_cast<std::size_t>(GetParam().beams / 2);
  ASSERT_LT(scan.ranges_meters[middle], 4.0f);
  scan.ranges_meters[middle] = 0.0f;
  const std::vector<FeatureObservation> trees = TreeExtractor().Extract(scan);
  ASSERT_EQ(trees.size(), 1u);
  EXPECT_NEAR(trees[0].radius_meters, 0.3, 0.02);
  EXPECT_LT((trees[0].center_robot - center).norm(), 0.03);
}

// One reading 8 cm short inside a trunk (a spurious return) is left out of the circle by RANSAC.
TEST_P(TreeExtractorOnSimulatedScans, OutlierInsideTrunkIsLeftOut) {
  const Eigen::Vector2d center(4.0, 0.0);
  const sim::World world = OneTrunk(center, 0.3);
  std::mt19937 rng(11);
  LaserScan scan = Simulate(world, 0.01, 0.0, rng);
  const std::size_t middle = static_cast<std::size_t>(GetParam().beams / 2) + 1;
  scan.ranges_meters[middle] -= 0.08f;
  const std::vector<FeatureObservation> trees = TreeExtractor().Extract(scan);
  ASSERT_EQ(trees.size(), 1u);
  EXPECT_NEAR(trees[0].radius_meters, 0.3, 0.01);
  EXPECT_LT((trees[0].center_robot - center).norm(), 0.02);
}

// The laser's noise is three times what the options say: the residuals show it, and the
// covariance grows with them instead of claiming a precision the scan does not have.
TEST_P(TreeExtractorOnSimulatedScans, CovarianceGrowsWithUnexpectedResiduals) {
  const Eigen::Vector2d center(5.0, -1.0);
  const sim::World world = OneTrunk(center, 0.3);
  TreeExtractorOptions options;
  options.range_stddev_meters = 0.01;
  options.bearing_stddev_radians = 0.0;
  options.max_point_residual_meters = 0.1;
  options.max_rms_residual_meters = 0.06;
  const TreeExtractor extractor(options);
  std::mt19937 rng(13);
  const int kScans = 300;
  int found = 0;
  double nees_sum = 0.0;
  for (int k = 0; k < kScans; ++k) {
    const auto trees = extractor.Extract(Simulate(world, 0.03, 0.0, rng));
    const FeatureObservation* tree = Nearest(trees, center);
    if (tree == nullptr || (tree->center_robot - center).norm() > 0.2) continue;
    ++found;
    nees_sum += Mahalanobis2(tree->center_robot - center, tree->covariance);
  }
  std::printf(
      "[ measured ] %d beams, 3 cm noise stated as 1 cm: found %d of %d, mean squared "
      "Mahalanobis %.2f\n",
      GetParam().beams, found, kScans, nees_sum / found);
  ASSERT_GE(found, 0.9 * kScans);
  EXPECT_LT(nees_sum / found, 4.0);  // 18 (= 9 × 2) without the inflation
}

// A short board with noise bends into arcs whose radius is within bounds; the line explains it
// as well, so it is never a tree.
TEST_P(TreeExtractorOnSimulatedScans, ShortNoisyBoardIsNeverATree) {
  sim::World world;
  world.walls.push_back({{2.0, -0.15}, {2.0, 0.15}});
  std::mt19937 rng(17);
  TreeExtractor extractor;
  int trees = 0, straight = 0;
  for (int k = 0; k < 300; ++k) {
    extractor.setInputCloud(ToCloud(Simulate(world, 0.01, 0.0, rng)));
    std::vector<FeatureObservation> found;
    extractor.compute(found);
    trees += static_cast<int>(found.size());
    for (const SegmentReport& s : extractor.segments()) {
      straight += s.verdict == SegmentVerdict::kStraight ? 1 : 0;
    }
  }
  EXPECT_EQ(trees, 0);
  EXPECT_GT(straight, 0) << "the line check never decided; the test no longer exercises it";
}

// 40° of a convex arc of radius 0.5 m (a curved panel): a circle within bounds fits it, but the
// points cover under half of the width that circle would show, so it is no trunk. The laser is
// precise (3 mm), so the arc is clearly not straight and the arc check is the one to decide.
TEST_P(TreeExtractorOnSimulatedScans, SliverOfLargeConvexArcIsRejected) {
  const Eigen::Vector2d center(3.5, 0.0);
  sim::World world;
  for (int k = -4; k < 4; ++k) {
    const double a0 = M_PI + k * 5.0 * kDegree, a1 = M_PI + (k + 1) * 5.0 * kDegree;
    world.walls.push_back({center + 0.5 * Eigen::Vector2d(std::cos(a0), std::sin(a0)),
                           center + 0.5 * Eigen::Vector2d(std::cos(a1), std::sin(a1))});
  }
  world.walls.push_back({{10.0, -10.0}, {10.0, 10.0}});
  std::mt19937 rng(19);
  const Cloud::Ptr cloud = ToCloud(Simulate(world, 0.003, 0.0, rng));
  TreeExtractorOptions options;
  options.range_stddev_meters = 0.003;
  TreeExtractor extractor(options);
  extractor.setInputCloud(cloud);
  std::vector<FeatureObservation> trees;
  extractor.compute(trees);
  EXPECT_TRUE(trees.empty()) << Describe(extractor.segments(), *cloud);
  const auto arc = SegmentsNear(extractor.segments(), *cloud, center, 0.55);
  ASSERT_EQ(arc.size(), 1u) << Describe(extractor.segments(), *cloud);
  EXPECT_EQ(arc[0].verdict, SegmentVerdict::kImplausibleArc) << ToString(arc[0].verdict);
}

// A 0.45 m trunk is found with the default bounds and rejected by its radius when the bounds
// exclude it from either side.
TEST_P(TreeExtractorOnSimulatedScans, RadiusOutsideTheBoundsIsRejected) {
  const sim::World world = OneTrunk({4.0, 1.0}, 0.45);
  std::mt19937 rng(23);
  const Cloud::Ptr cloud = ToCloud(Simulate(world, 0.01, 0.0, rng));
  const auto verdict_of_trunk = [&](const TreeExtractorOptions& options) {
    TreeExtractor extractor(options);
    extractor.setInputCloud(cloud);
    std::vector<FeatureObservation> trees;
    extractor.compute(trees);
    const auto trunk = SegmentsNear(extractor.segments(), *cloud, {4.0, 1.0}, 0.5);
    EXPECT_EQ(trunk.size(), 1u) << Describe(extractor.segments(), *cloud);
    const bool is_tree = trunk.size() == 1 && trunk[0].verdict == SegmentVerdict::kTree;
    EXPECT_EQ(trees.size(), is_tree ? 1u : 0u);
    return trunk.empty() ? SegmentVerdict::kTooFewPoints : trunk[0].verdict;
  };
  EXPECT_EQ(verdict_of_trunk({}), SegmentVerdict::kTree);
  TreeExtractorOptions small;
  small.max_radius_meters = 0.4;
  EXPECT_EQ(verdict_of_trunk(small), SegmentVerdict::kRadiusOutOfBounds);
  TreeExtractorOptions large;
  large.min_radius_meters = 0.5;
  EXPECT_EQ(verdict_of_trunk(large), SegmentVerdict::kRadiusOutOfBounds);
}

INSTANTIATE_TEST_SUITE_P(Beams, TreeExtractorOnSimulatedScans,
                         ::testing::Values(Resolution{180, kDegree}, Resolution{361, 0.5 * kDegree}),
                         [](const ::testing::TestParamInfo<Resolution>& info) {
                           return std::to_string(info.param.beams) + "Beams";
                         });

// ---------------------------------------------------------------------------------------------
// Contract.

TEST(TreeExtractorOptions, DefaultsAreValid) { EXPECT_NO_THROW(TreeExtractor{}); }

TEST(TreeExtractorOptions, InvalidOptionsNameTheField) {
  const std::vector<std::pair<std::string, std::function<void(TreeExtractorOptions&)>>> cases = {
      {"max_jump_meters", [](auto& o) { o.max_jump_meters = 0.0; }},
      {"max_jump_range_fraction", [](auto& o) { o.max_jump_range_fraction = -0.1; }},
      {"max_bearing_gap_radians", [](auto& o) { o.max_bearing_gap_radians = 0.0; }},
      {"min_range_meters", [](auto& o) { o.min_range_meters = -1.0; }},
      {"max_range_meters", [](auto& o) { o.max_range_meters = 0.01; }},
      {"min_points", [](auto& o) { o.min_points = 2; }},
      {"max_points", [](auto& o) { o.max_points = 3; }},
      {"min_width_meters", [](auto& o) { o.min_width_meters = -0.1; }},
      {"max_width_meters", [](auto& o) { o.max_width_meters = 0.01; }},
      {"min_radius_meters", [](auto& o) { o.min_radius_meters = 0.0; }},
      {"max_radius_meters", [](auto& o) { o.max_radius_meters = 0.04; }},
      {"max_point_residual_meters", [](auto& o) { o.max_point_residual_meters = 0.0; }},
      {"min_inlier_fraction", [](auto& o) { o.min_inlier_fraction = 1.5; }},
      {"ransac_max_iterations", [](auto& o) { o.ransac_max_iterations = 0; }},
      {"max_rms_residual_meters", [](auto& o) { o.max_rms_residual_meters = -0.01; }},
      {"min_line_rms_ratio", [](auto& o) { o.min_line_rms_ratio = -1.0; }},
      {"min_arc_coverage", [](auto& o) { o.min_arc_coverage = -0.5; }},
      {"max_arc_coverage", [](auto& o) { o.max_arc_coverage = 0.4; }},
      {"range_stddev_meters", [](auto& o) { o.range_stddev_meters = 0.0; }},
      {"bearing_stddev_radians", [](auto& o) { o.bearing_stddev_radians = -0.001; }},
      {"range_stddev_meters", [](auto& o) { o.range_stddev_meters = std::nan(""); }},
  };
  for (const auto& [field, spoil] : cases) {
    TreeExtractorOptions options;
    spoil(options);
    try {
      TreeExtractor extractor(options);
      ADD_FAILURE() << field << ": no exception";
    } catch (const std::invalid_argument& error) {
      EXPECT_NE(std::string(error.what()).find("TreeExtractorOptions." + field + " "), std::string::npos)
          << field << ": " << error.what();
    }
  }
}

TEST(TreeExtractor, ComputeWithoutInputThrows) {
  TreeExtractor extractor;
  std::vector<FeatureObservation> trees;
  EXPECT_THROW(extractor.compute(trees), std::logic_error);
}

TEST(TreeExtractor, ComputeReplacesPreviousTrees) {
  TreeExtractor extractor;
  std::vector<FeatureObservation> trees(3);
  extractor.setInputCloud(std::make_shared<Cloud>());
  extractor.compute(trees);
  EXPECT_TRUE(trees.empty());
  EXPECT_TRUE(extractor.segments().empty());
}

TEST(TreeExtractor, ExtractRejectsZeroAngleIncrement) {
  LaserScan scan;
  scan.ranges_meters = {1.0f, 1.0f};
  try {
    TreeExtractor().Extract(scan);
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("angle_increment_radians"), std::string::npos);
  }
}

}  // namespace
}  // namespace raslam::features
