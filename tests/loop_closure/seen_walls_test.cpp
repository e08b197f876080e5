#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "raslam/loop_closure/seen_walls.hpp"
#include "raslam/sim/world.hpp"

namespace raslam::loop_closure {
namespace {

// A corridor 2 m wide along x (walls y = 0 and y = 2, from x = 0 to 40) with a doorway in its
// upper wall from x = 14 to 16 into a side corridor (walls x = 14 and x = 16 up to y = 8). The
// old visit drove towards -x past the doorway; the new scan looks towards +x from x = 13.5.
sim::World Corridor() {
  sim::World world;
  const auto wall = [&](double x0, double y0, double x1, double y1) {
    world.walls.push_back({Eigen::Vector2d(x0, y0), Eigen::Vector2d(x1, y1)});
  };
  wall(0, 0, 40, 0);
  wall(0, 2, 14, 2);
  wall(16, 2, 40, 2);
  wall(14, 2, 14, 8);
  wall(16, 2, 16, 8);
  wall(14, 8, 16, 8);
  return world;
}

// A 180° scan of 361 beams, 30 m range, at `pose`, as points in the robot frame.
SeenWalls::Points Scan(const sim::World& world, const Pose2& pose) {
  SeenWalls::Points points;
  for (int i = 0; i <= 360; ++i) {
    const double bearing = -M_PI / 2 + i * M_PI / 360;
    const auto range = world.CastRay(pose.translation(), pose.theta() + bearing, 30.0);
    if (range) points.emplace_back(*range * std::cos(bearing), *range * std::sin(bearing));
  }
  return points;
}

// The old visit's keyframes, facing -x at x = 17 .., 20, in the frame of the first.
SeenWalls OldVisit(const sim::World& world, bool with_a_spurious_return) {
  SeenWalls walls;
  const Pose2 first(17.0, 1.0, M_PI);
  for (int k = 0; k < 7; ++k) {
    const Pose2 pose(17.0 + 0.5 * k, 1.0, M_PI);
    SeenWalls::Points points = Scan(world, pose);
    // One scan's stray return in the middle of the corridor, where the new scan's beams pass.
    if (with_a_spurious_return && k == 3) {
      const Eigen::Vector2d stray = (pose.inverse() * Pose2(14.5, 1.2, 0.0)).translation();
      points.emplace_back(static_cast<float>(stray.x()), static_cast<float>(stray.y()));
    }
    walls.AddKeyframe(points, Between(first, pose));
  }
  return walls;
}

TEST(SeenWalls, ABeamThroughTheDoorwayAtTheWrongPlaceCrossesTheOldVisitsWall) {
  const sim::World world = Corridor();
  const SeenWalls walls = OldVisit(world, false);
  const Pose2 first(17.0, 1.0, M_PI);
  const Pose2 truth(13.5, 1.0, 0.0);
  const SeenWalls::Points scan = Scan(world, truth);
  // Where the scan was taken, its beams agree with what the old visit saw; slid 2 m along the
  // corridor (the doorway's far edge on its near edge), the beams through the doorway hit the
  // old visit's upper wall at x = 16 .. 18.
  const double at_truth = walls.ThroughFraction(scan, Between(first, truth), Pose2());
  const double slid = walls.ThroughFraction(scan, Between(first, truth * Pose2(2.0, 0.0, 0.0)), Pose2());
  std::printf("[ measured ] beams through seen walls: %.3f at the true pose, %.3f slid 2 m\n", at_truth, slid);
  EXPECT_LT(at_truth, 0.02);
  EXPECT_GT(slid, 0.1);
}

TEST(SeenWalls, OneScansStrayReturnBlocksNothing) {
  const sim::World world = Corridor();
  const Pose2 first(17.0, 1.0, M_PI);
  const Pose2 truth(13.5, 1.0, 0.0);
  const SeenWalls::Points scan = Scan(world, truth);
  const double clean = OldVisit(world, false).ThroughFraction(scan, Between(first, truth), Pose2());
  const double stray = OldVisit(world, true).ThroughFraction(scan, Between(first, truth), Pose2());
  EXPECT_DOUBLE_EQ(stray, clean);
}

TEST(SeenWalls, TheLasersMountingMovesTheBeamsOrigin) {
  // The same returns seen from a laser 0.5 m ahead of the robot: placing the robot 0.5 m behind
  // the true laser pose puts the beams where they were taken.
  const sim::World world = Corridor();
  const SeenWalls walls = OldVisit(world, false);
  const Pose2 first(17.0, 1.0, M_PI);
  const Pose2 laser(13.5, 1.0, 0.0), robot_from_laser(0.5, 0.0, 0.0);
  SeenWalls::Points robot_points;
  for (const Eigen::Vector2f& p : Scan(world, laser)) robot_points.emplace_back(p.x() + 0.5f, p.y());
  const Pose2 robot = laser * robot_from_laser.inverse();
  EXPECT_LT(walls.ThroughFraction(robot_points, Between(first, robot), robot_from_laser), 0.02);
  EXPECT_GT(walls.ThroughFraction(robot_points, Between(first, robot * Pose2(2.0, 0.0, 0.0)), robot_from_laser), 0.1);
}

}  // namespace
}  // namespace raslam::loop_closure
