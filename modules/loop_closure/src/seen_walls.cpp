#include "raslam/loop_closure/seen_walls.hpp"

#include <cmath>

namespace raslam::loop_closure {
namespace {

std::int64_t Key(const Eigen::Vector2d& q) {
  // Shifted as unsigned: a negative cell index may not be shifted left.
  const auto ix = static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(q.x() / SeenWalls::kCellMeters)));
  const auto iy = static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(q.y() / SeenWalls::kCellMeters)));
  return static_cast<std::int64_t>((ix << 32) ^ (iy & 0xffffffffu));
}

// The cell of q and its eight neighbours.
void AddWithNeighbours(const Eigen::Vector2d& q, std::unordered_set<std::int64_t>* cells) {
  for (int dx = -1; dx <= 1; ++dx)
    for (int dy = -1; dy <= 1; ++dy) cells->insert(Key(q + SeenWalls::kCellMeters * Eigen::Vector2d(dx, dy)));
}

Eigen::Vector2d Apply(const Pose2& pose, const Eigen::Vector2f& p) {
  return pose.rotation() * p.cast<double>() + pose.translation();
}

}  // namespace

void SeenWalls::AddKeyframe(const Points& points, const Pose2& walls_from_points) {
  std::unordered_set<std::int64_t> near;
  for (const Eigen::Vector2f& p : points) {
    const Eigen::Vector2d q = Apply(walls_from_points, p);
    AddWithNeighbours(q, &near);
    occupied_.insert(Key(q));
  }
  for (const std::int64_t cell : near) ++keyframes_near_[cell];
}

double SeenWalls::ThroughFraction(const Points& points_robot, const Pose2& walls_from_robot,
                                  const Pose2& robot_from_laser) const {
  std::unordered_set<std::int64_t> own;  // where the new scan itself saw something
  std::vector<Eigen::Vector2d> returns;
  returns.reserve(points_robot.size());
  for (const Eigen::Vector2f& p : points_robot) {
    returns.push_back(Apply(walls_from_robot, p));
    AddWithNeighbours(returns.back(), &own);
  }
  const Eigen::Vector2d origin = (walls_from_robot * robot_from_laser).translation();
  std::size_t through = 0, beams = 0;
  for (std::size_t i = 0; i < returns.size(); i += 2) {
    const Eigen::Vector2d beam = returns[i] - origin;
    const double range = beam.norm();
    if (range < 0.6) continue;
    ++beams;
    for (double r = 0.2; r < range - kBeforeReturnMeters; r += 0.5 * kCellMeters) {
      const std::int64_t cell = Key(origin + beam * (r / range));
      if (occupied_.count(cell) == 0 || own.count(cell) != 0) continue;
      const auto near = keyframes_near_.find(cell);
      if (near != keyframes_near_.end() && near->second >= 2) {
        ++through;
        break;
      }
    }
  }
  return beams > 0 ? static_cast<double>(through) / static_cast<double>(beams) : 0.0;
}

}  // namespace raslam::loop_closure
