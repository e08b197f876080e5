#include <gtest/gtest.h>

#include "raslam/gpf/grid_likelihood_term.hpp"
#include "raslam/grid/likelihood_field_matcher.hpp"
#include "raslam/grid/occupancy_grid.hpp"
#include "raslam/sim/simulator.hpp"
#include "raslam/sim/world.hpp"
#include "test_support.hpp"

namespace raslam::grid {
namespace {

using Points = LikelihoodFieldMatcher::Points;

// A map of the demo world from the first 60 simulated scans at their true poses, and a later
// scan with its true pose: the matcher must find that pose from a perturbed start.
class LikelihoodFieldOnSimulatedMap : public ::testing::Test {
 protected:
  void SetUp() override {
    sim::Simulator simulator(sim::MakeDemoWorld(), sim::MakeDemoPath());
    grid_ = std::make_shared<OccupancyGrid>();
    Frame frame;
    for (int k = 0; k < 70 && simulator.Next(frame); ++k) {
      const Pose2 truth = simulator.ground_truth().back().pose;
      if (k < 60) {
        grid_->InsertScan(frame.scan, truth);
        continue;
      }
      truth_ = truth;
      points_.clear();
      for (std::size_t i = 0; i < frame.scan.ranges_meters.size(); ++i) {
        const double r = frame.scan.ranges_meters[i];
        if (r >= frame.scan.no_return_range_meters) continue;
        const double a = frame.scan.angle_min_radians + static_cast<double>(i) * frame.scan.angle_increment_radians;
        points_.emplace_back(static_cast<float>(r * std::cos(a)), static_cast<float>(r * std::sin(a)));
      }
    }
  }
  std::shared_ptr<OccupancyGrid> grid_;
  Pose2 truth_;
  Points points_;
};

TEST_F(LikelihoodFieldOnSimulatedMap, MatcherRecoversThePoseFromAPerturbedStart) {
  LikelihoodFieldMatcher matcher;
  const Pose2 start = truth_ * Pose2(0.08, -0.05, 0.03);
  const LikelihoodFieldMatch match = matcher.Match(*grid_, points_, start);
  ASSERT_TRUE(match.accepted) << match.failure;
  // Within about half a 5 cm cell: the field holds distances to occupied cell centres.
  EXPECT_TRUE(testing::PosesNear(truth_, match.map_from_robot, 0.03, 0.005));
  EXPECT_LT(match.mean_distance_meters, 0.1);
}

TEST_F(LikelihoodFieldOnSimulatedMap, MatcherRejectsACorrectionBeyondItsBound) {
  LikelihoodFieldMatcherOptions options;
  options.max_correction_meters = 0.01;
  LikelihoodFieldMatcher matcher(options);
  const LikelihoodFieldMatch match = matcher.Match(*grid_, points_, truth_ * Pose2(0.08, 0.0, 0.0));
  EXPECT_FALSE(match.accepted);
  EXPECT_EQ(match.failure, "correction too large");
  EXPECT_TRUE(testing::PosesNear(truth_ * Pose2(0.08, 0.0, 0.0), match.map_from_robot, 0.0, 0.0));
}

TEST_F(LikelihoodFieldOnSimulatedMap, GridTermPrefersTheTruePose) {
  gpf::GridLikelihoodOptions options;
  options.point_stride = 4;
  gpf::GridLikelihoodTerm term(grid_, options);
  term.SetScan(points_);
  EXPECT_EQ(term.point_count(), (points_.size() + 3) / 4);
  const double at_truth = term.LogLikelihood(truth_);
  EXPECT_GT(at_truth, term.LogLikelihood(truth_ * Pose2(0.1, 0.0, 0.0)));
  EXPECT_GT(at_truth, term.LogLikelihood(truth_ * Pose2(0.0, 0.0, 0.05)));
}

// A straight corridor 2.05 m wide, mapped from poses every 0.25 m over 10 m of it by a laser whose
// beams point 45-135 degrees off the axis to either side (steep incidence: a grazing beam would
// clear cells of the wall it runs along), and the endpoints of such a scan from the middle.
struct Corridor {
  std::shared_ptr<OccupancyGrid> grid = std::make_shared<OccupancyGrid>();
  Points points;

  Corridor() {
    sim::World world;
    // At ±1.025 m the walls run through cell centres, so the field has its zero on them.
    world.walls = {{{-30.0, -1.025}, {30.0, -1.025}}, {{-30.0, 1.025}, {30.0, 1.025}}};
    for (double x = -5.0; x <= 5.0; x += 0.25) {
      for (const double side : {-1.0, 1.0}) {
        LaserScan scan;
        scan.angle_min_radians = side * M_PI / 2 - M_PI / 4;
        scan.angle_increment_radians = M_PI / 180.0;
        scan.no_return_range_meters = 50.0f;
        for (int i = 0; i <= 90; ++i) {
          const double angle = scan.angle_min_radians + i * scan.angle_increment_radians;
          const auto range = world.CastRay({x, 0.0}, angle, 20.0);
          scan.ranges_meters.push_back(range ? static_cast<float>(*range) : 50.0f);
          if (range && x == 0.0) points.emplace_back(*range * std::cos(angle), *range * std::sin(angle));
        }
        grid->InsertScan(scan, Pose2(x, 0.0, 0.0));
      }
    }
  }
};

// With a prior the result is the posterior mode: the map fixes the across-corridor offset and
// the heading, the prior alone holds the position along the axis, and the information says so.
TEST(LikelihoodFieldMatcher, APriorHoldsTheDirectionTheMapDoesNotConstrain) {
  const Corridor corridor;
  LikelihoodFieldMatcherOptions options;
  options.max_correction_meters = 1.0;
  const LikelihoodFieldMatcher matcher(options);
  PoseGaussian prior;
  prior.mean = Pose2(0.2, 0.06, 0.02);  // 0.2 m along, 6 cm across, 0.02 rad off the truth
  prior.covariance = Eigen::Vector3d(0.05 * 0.05, 0.05 * 0.05, 0.05 * 0.05).asDiagonal();
  const LikelihoodFieldMatch match = matcher.Match(*corridor.grid, corridor.points, prior.mean, &prior);
  ASSERT_TRUE(match.accepted) << match.failure;
  EXPECT_NEAR(match.map_from_robot.x(), 0.2, 0.01);  // along: the prior's value
  EXPECT_NEAR(match.map_from_robot.y(), 0.0, 0.01);
  EXPECT_NEAR(match.map_from_robot.theta(), 0.0, 0.005);
  // Along the axis the information is the prior's, across it far more.
  EXPECT_NEAR(match.information(0, 0), 1.0 / (0.05 * 0.05), 0.1 / (0.05 * 0.05));
  EXPECT_GT(match.information(1, 1), 20.0 * match.information(0, 0));
  EXPECT_THROW(
      matcher.Match(*corridor.grid, corridor.points, prior.mean, &static_cast<const PoseGaussian&>(PoseGaussian{})),
      std::invalid_argument);
}

TEST(LikelihoodFieldMatcher, EmptyMapGivesTooFewPoints) {
  OccupancyGrid grid;
  const Points points(50, Eigen::Vector2f(1.0f, 0.0f));
  const LikelihoodFieldMatch match = LikelihoodFieldMatcher().Match(grid, points, Pose2());
  EXPECT_FALSE(match.accepted);
  EXPECT_EQ(match.failure, "too few points near the map");
}

}  // namespace
}  // namespace raslam::grid
