// Global localization in a known map: the map is built from the simulator's scans at their true
// poses, so the true pose of every later scan is known in it exactly.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "raslam/relocalization/global_localizer.hpp"
#include "raslam/sim/simulator.hpp"
#include "test_support.hpp"

namespace raslam::relocalization {
namespace {

/// The valid returns of a simulated scan as points (the simulated laser sits at the robot).
Points ToPoints(const LaserScan& scan) {
  Points points;
  for (std::size_t i = 0; i < scan.ranges_meters.size(); ++i) {
    const double r = scan.ranges_meters[i];
    if (!(r > 0.1) || r >= scan.no_return_range_meters || r >= 30.0) continue;
    const double a = scan.angle_min_radians + static_cast<double>(i) * scan.angle_increment_radians;
    points.emplace_back(static_cast<float>(r * std::cos(a)), static_cast<float>(r * std::sin(a)));
  }
  return points;
}

struct Recorded {
  std::vector<Points> points;
  std::vector<Pose2> truth;  ///< map_from_robot, the map being the world
  std::shared_ptr<grid::OccupancyGrid> map;
};

/// Drives the simulator through `world` along `path` and maps every scan at its true pose.
Recorded Record(sim::World world, std::vector<Eigen::Vector2d> path) {
  sim::SimulatorOptions options;
  options.with_odometry = false;
  sim::Simulator simulator(std::move(world), std::move(path), options);
  Recorded recorded;
  recorded.map = std::make_shared<grid::OccupancyGrid>();
  Frame frame;
  while (simulator.Next(frame)) {
    const Pose2 truth = simulator.ground_truth().back().pose;
    recorded.map->InsertScan(frame.scan, truth);
    recorded.points.push_back(ToPoints(frame.scan));
    recorded.truth.push_back(truth);
  }
  return recorded;
}

const Recorded& DemoBuilding() {
  static const Recorded recorded = Record(sim::MakeDemoWorld(), sim::MakeDemoPath());
  return recorded;
}

TEST(MapAgreement, IsTheFractionOfPointsNearWalls) {
  const Recorded& demo = DemoBuilding();
  const std::size_t k = demo.truth.size() / 2;
  const double at_truth = MapAgreement(*demo.map, demo.points[k], demo.truth[k], 0.1);
  const double shifted = MapAgreement(*demo.map, demo.points[k], demo.truth[k] * Pose2(0.0, 0.0, 0.3), 0.1);
  std::printf("  agreement at the true pose %.3f, turned by 0.3 rad %.3f\n", at_truth, shifted);
  EXPECT_GT(at_truth, 0.9);
  EXPECT_LT(shifted, 0.5);
  EXPECT_EQ(MapAgreement(*demo.map, Points{}, demo.truth[k], 0.1), 0.0);
}

TEST(GlobalLocalizer, SearchFindsTheTruePoseAmongItsHypotheses) {
  const Recorded& demo = DemoBuilding();
  GlobalLocalizer localizer(demo.map);
  std::size_t found = 0, tried = 0;
  for (std::size_t k = 10; k < demo.truth.size(); k += demo.truth.size() / 8) {
    ++tried;
    const std::vector<Hypothesis> hypotheses = localizer.Search(demo.points[k]);
    ASSERT_FALSE(hypotheses.empty());
    std::size_t rank = hypotheses.size();
    for (std::size_t i = 0; i < hypotheses.size(); ++i) {
      const Pose2 error = Between(demo.truth[k], hypotheses[i].map_from_robot);
      if (error.translation().norm() < 0.2 && std::abs(error.theta()) < 0.05) {
        rank = i;
        break;
      }
    }
    std::printf("  scan %zu: true pose at rank %zu of %zu\n", k, rank, hypotheses.size());
    found += rank < hypotheses.size();
  }
  EXPECT_EQ(found, tried);
}

TEST(GlobalLocalizer, UpdateAcceptsTheTruePoseFromAnyStart) {
  const Recorded& demo = DemoBuilding();
  GlobalLocalizer localizer(demo.map);
  for (std::size_t start = 5; start + 60 < demo.truth.size(); start += demo.truth.size() / 6) {
    localizer.Reset();
    std::optional<PoseGaussian> accepted;
    std::size_t k = start;
    for (; k < start + 60 && !accepted; ++k) {
      const Pose2 increment = k == start ? Pose2() : Between(demo.truth[k - 1], demo.truth[k]);
      accepted = localizer.Update(demo.points[k], increment, 0.2 * static_cast<double>(k));
    }
    ASSERT_TRUE(accepted) << "no pose accepted within 60 scans from scan " << start;
    const std::size_t at = k - 1;
    std::printf("  from scan %zu: accepted at scan %zu, %zu searches so far\n", start, at, localizer.searches());
    EXPECT_TRUE(testing::PosesNear(demo.truth[at], accepted->mean, 0.1, 0.03));
    EXPECT_GE(at - start + 1, localizer.options().min_frames);
  }
}

/// A square room seen from its centre looks the same at four headings: no pose may win.
TEST(GlobalLocalizer, SymmetricRoomIsNeverAccepted) {
  sim::World room;
  const auto wall = [&](double x0, double y0, double x1, double y1) {
    room.walls.push_back({Eigen::Vector2d(x0, y0), Eigen::Vector2d(x1, y1)});
  };
  wall(-5, -5, 5, -5), wall(5, -5, 5, 5), wall(5, 5, -5, 5), wall(-5, 5, -5, -5);
  // Spins in place at the centre: every scan is symmetric under quarter turns.
  const Recorded spin = Record(room, {Eigen::Vector2d(0.0, 0.0), Eigen::Vector2d(0.01, 0.0), Eigen::Vector2d(0.0, 0.01),
                                      Eigen::Vector2d(-0.01, 0.0), Eigen::Vector2d(0.0, 0.0)});
  ASSERT_GT(spin.truth.size(), 12u);
  GlobalLocalizer localizer(spin.map);
  for (std::size_t k = 0; k < spin.truth.size(); ++k) {
    const Pose2 increment = k == 0 ? Pose2() : Between(spin.truth[k - 1], spin.truth[k]);
    EXPECT_FALSE(localizer.Update(spin.points[k], increment, 0.2 * static_cast<double>(k))) << "scan " << k;
  }
  ASSERT_FALSE(localizer.hypotheses().empty());
  std::printf("  %zu hypotheses left, the best at probability %.3f\n", localizer.hypotheses().size(),
              std::exp(localizer.hypotheses().front().log_weight));
  EXPECT_LT(std::exp(localizer.hypotheses().front().log_weight), 0.5);
}

TEST(GlobalLocalizer, RejectsInvalidOptions) {
  const Recorded& demo = DemoBuilding();
  GlobalLocalizerOptions options;
  options.heading_step_radians = 0.0;
  EXPECT_THROW(GlobalLocalizer(demo.map, options), std::invalid_argument);
  options = {};
  options.min_probability = 0.4;
  EXPECT_THROW(GlobalLocalizer(demo.map, options), std::invalid_argument);
  EXPECT_THROW(GlobalLocalizer(nullptr), std::invalid_argument);
}

}  // namespace
}  // namespace raslam::relocalization
