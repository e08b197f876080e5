#pragma once

#include <optional>
#include <vector>

#include <Eigen/Core>

namespace raslam::sim {

struct Wall {
  Eigen::Vector2d from;
  Eigen::Vector2d to;
};

struct Pillar {
  Eigen::Vector2d center;
  double radius_meters = 0.0;
};

/// A planar world of wall segments and round pillars, in metres.
struct World {
  std::vector<Wall> walls;
  std::vector<Pillar> pillars;

  /// Distance from `origin` along the unit direction at `angle_radians` to the first surface
  /// within `max_range_meters`, or nullopt when the ray hits nothing.
  std::optional<double> CastRay(const Eigen::Vector2d& origin, double angle_radians,
                                double max_range_meters) const;
};

/// The built-in demo world: a building of about 30 m x 20 m with a corridor loop around a central
/// block, a few rooms, and round pillars in the hall. The demo path runs inside it.
World MakeDemoWorld();

}  // namespace raslam::sim
