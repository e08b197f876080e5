#pragma once

#include <cstdint>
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

/// A person walking to and fro along a polyline (from the first point to the last and back, over
/// and over) at a constant speed: a round obstacle that moves, which the map must not keep.
struct Walker {
  std::vector<Eigen::Vector2d> path;  ///< at least two points
  double speed_meters_per_second = 1.0;
  double radius_meters = 0.25;
  double start_offset_meters = 0.0;  ///< how far along the to-and-fro walk it is at time 0

  /// Where it is at `time_seconds` (seconds from the start of the run).
  Eigen::Vector2d PositionAt(double time_seconds) const;
};

/// A planar world of wall segments and round pillars, in metres, and the people walking in it.
struct World {
  std::vector<Wall> walls;
  std::vector<Pillar> pillars;
  std::vector<Walker> walkers;

  /// Distance from `origin` along the unit direction at `angle_radians` to the first surface
  /// within `max_range_meters`, or nullopt when the ray hits nothing. `moving`: more round
  /// obstacles for this ray (the walkers where they are now); the static world alone when null.
  std::optional<double> CastRay(const Eigen::Vector2d& origin, double angle_radians, double max_range_meters,
                                const std::vector<Pillar>* moving = nullptr) const;

  /// The walkers at `time_seconds`, as pillars.
  std::vector<Pillar> WalkersAt(double time_seconds) const;
};

/// `count` people walking to and fro along stretches of `route` (where the robot drives, so it
/// meets them), each 8 to 20 m of the route long, at 0.8 to 1.4 m/s, radius 0.25 m, starting at
/// different points of their walk. Deterministic from `seed` on every standard library (no std
/// distributions). Empty for count 0 or a route shorter than 8 m.
std::vector<Walker> MakeWalkersAlong(const std::vector<Eigen::Vector2d>& route, int count, std::uint32_t seed);

/// The built-in demo world: a building of about 30 m x 20 m with a corridor loop around a central
/// block, a few rooms, and round pillars in the hall. The demo path runs inside it.
World MakeDemoWorld();

/// A park of 60 m x 40 m for the tree-feature tests: about 90 trunks of radius 0.1 to 0.5 m,
/// at least 3 m apart and at least 2.5 m from the park path, and two stretches of wall along
/// its edges. Fixed layout (its own seeded generator), so tests see the same park every run.
World MakeParkWorld();

/// The path through MakeParkWorld(): one loop around the park's inner lawn and back along the
/// middle, about 160 m.
std::vector<Eigen::Vector2d> MakeParkPath();

}  // namespace raslam::sim
