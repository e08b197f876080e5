#include <gtest/gtest.h>

#include "raslam/gpf/grid_likelihood_term.hpp"
#include "raslam/grid/likelihood_field_matcher.hpp"
#include "raslam/grid/occupancy_grid.hpp"
#include "raslam/sim/simulator.hpp"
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
  gpf::GridLikelihoodTerm term(grid_, gpf::GridLikelihoodOptions{});
  term.SetScan(points_);
  EXPECT_EQ(term.point_count(), (points_.size() + 3) / 4);
  const double at_truth = term.LogLikelihood(truth_);
  EXPECT_GT(at_truth, term.LogLikelihood(truth_ * Pose2(0.1, 0.0, 0.0)));
  EXPECT_GT(at_truth, term.LogLikelihood(truth_ * Pose2(0.0, 0.0, 0.05)));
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
