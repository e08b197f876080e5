#include "raslam/sim/world.hpp"

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <random>
#include <vector>

namespace raslam::sim {
namespace {

// Plain doubles rather than Eigen expressions: this is the inner loop of the simulator
// (beams x walls per frame) and it should stay fast in unoptimised builds too.

// Ray o + t·d against segment a + s·e, e = b - a, s in [0, 1]: solving o + t·d = a + s·e by
// Cramer's rule gives t = (a - o) × e / (d × e) and s = (a - o) × d / (d × e). Parallel rays miss.
std::optional<double> RaySegment(double ox, double oy, double dx, double dy, const Wall& wall) {
  const double ex = wall.to.x() - wall.from.x(), ey = wall.to.y() - wall.from.y();
  const double denominator = dx * ey - dy * ex;
  if (std::abs(denominator) < 1e-12) return std::nullopt;
  const double ax = wall.from.x() - ox, ay = wall.from.y() - oy;
  const double t = (ax * ey - ay * ex) / denominator;
  const double s = (ax * dy - ay * dx) / denominator;
  if (t < 0.0 || s < 0.0 || s > 1.0) return std::nullopt;
  return t;
}

// Ray o + t·d (|d| = 1) against the circle |p - c| = r: t² + 2(f·d)t + |f|² - r² = 0 with f = o - c.
// The nearer non-negative root; from inside the pillar that is the far root.
std::optional<double> RayCircle(double ox, double oy, double dx, double dy, const Pillar& pillar) {
  const double fx = ox - pillar.center.x(), fy = oy - pillar.center.y();
  const double half_b = fx * dx + fy * dy;
  const double c = fx * fx + fy * fy - pillar.radius_meters * pillar.radius_meters;
  const double discriminant = half_b * half_b - c;
  if (discriminant < 0.0) return std::nullopt;
  const double root = std::sqrt(discriminant);
  if (-half_b - root >= 0.0) return -half_b - root;
  if (-half_b + root >= 0.0) return -half_b + root;
  return std::nullopt;
}

void AddPolyline(World& world, std::initializer_list<Eigen::Vector2d> points) {
  const Eigen::Vector2d* previous = nullptr;
  for (const Eigen::Vector2d& point : points) {
    if (previous != nullptr) world.walls.push_back({*previous, point});
    previous = &point;
  }
}

void AddWall(World& world, double x0, double y0, double x1, double y1) { world.walls.push_back({{x0, y0}, {x1, y1}}); }

void AddBox(World& world, double x_min, double y_min, double x_max, double y_max) {
  AddPolyline(world, {{x_min, y_min}, {x_max, y_min}, {x_max, y_max}, {x_min, y_max}, {x_min, y_min}});
}

// How far along `path` each of its points lies, metres (0 for the first).
std::vector<double> DistancesAlong(const std::vector<Eigen::Vector2d>& path) {
  std::vector<double> at;
  at.reserve(path.size());
  for (std::size_t i = 0; i < path.size(); ++i) at.push_back(i == 0 ? 0.0 : at.back() + (path[i] - path[i - 1]).norm());
  return at;
}

// The point `distance` metres along `path` (at least two points), clamped to its ends; `at` is
// DistancesAlong(path).
Eigen::Vector2d PointAlong(const std::vector<Eigen::Vector2d>& path, const std::vector<double>& at, double distance) {
  const std::size_t after = static_cast<std::size_t>(std::upper_bound(at.begin(), at.end(), distance) - at.begin());
  const std::size_t i = std::clamp<std::size_t>(after, 1, path.size() - 1);
  const double length = at[i] - at[i - 1];
  const double fraction = length > 0.0 ? std::clamp((distance - at[i - 1]) / length, 0.0, 1.0) : 0.0;
  return path[i - 1] + fraction * (path[i] - path[i - 1]);
}

}  // namespace

Eigen::Vector2d Walker::PositionAt(double time_seconds) const {
  if (path.size() < 2) return path.empty() ? Eigen::Vector2d::Zero() : path.front();
  const std::vector<double> at = DistancesAlong(path);
  const double one_way = at.back();
  if (one_way <= 0.0) return path.front();
  // Distance walked, folded onto one way: the walk goes out along the path and back.
  double along = std::fmod(start_offset_meters + speed_meters_per_second * time_seconds, 2.0 * one_way);
  if (along < 0.0) along += 2.0 * one_way;
  if (along > one_way) along = 2.0 * one_way - along;
  return PointAlong(path, at, along);
}

std::vector<Walker> MakeWalkersAlong(const std::vector<Eigen::Vector2d>& route, int count, std::uint32_t seed) {
  constexpr double kShortestWalkMeters = 8.0, kLongestWalkMeters = 20.0;
  constexpr double kSlowestMetersPerSecond = 0.8, kFastestMetersPerSecond = 1.4;
  std::vector<Walker> walkers;
  if (route.size() < 2) return walkers;
  const std::vector<double> at = DistancesAlong(route);
  if (count <= 0 || at.back() < kShortestWalkMeters) return walkers;
  std::seed_seq sequence{seed, 0x77616c6bu};
  std::mt19937 rng(sequence);
  const auto unit = [&rng] { return static_cast<double>(rng()) / 4294967296.0; };  // [0, 1)
  for (int k = 0; k < count; ++k) {
    const double length =
        std::min(at.back(), kShortestWalkMeters + unit() * (kLongestWalkMeters - kShortestWalkMeters));
    const double start = unit() * (at.back() - length);
    Walker walker;
    walker.path.push_back(PointAlong(route, at, start));
    for (std::size_t i = 0; i < route.size(); ++i) {
      if (at[i] > start && at[i] < start + length) walker.path.push_back(route[i]);
    }
    walker.path.push_back(PointAlong(route, at, start + length));
    walker.speed_meters_per_second =
        kSlowestMetersPerSecond + unit() * (kFastestMetersPerSecond - kSlowestMetersPerSecond);
    walker.start_offset_meters = unit() * 2.0 * length;
    walkers.push_back(walker);
  }
  return walkers;
}

std::vector<Pillar> World::WalkersAt(double time_seconds) const {
  std::vector<Pillar> now;
  now.reserve(walkers.size());
  for (const Walker& walker : walkers) now.push_back({walker.PositionAt(time_seconds), walker.radius_meters});
  return now;
}

std::optional<double> World::CastRay(const Eigen::Vector2d& origin, double angle_radians, double max_range_meters,
                                     const std::vector<Pillar>* moving) const {
  const double ox = origin.x(), oy = origin.y();
  const double dx = std::cos(angle_radians), dy = std::sin(angle_radians);
  std::optional<double> nearest;
  const auto keep_nearer = [&](const std::optional<double>& t) {
    if (t && *t <= max_range_meters && (!nearest || *t < *nearest)) nearest = t;
  };
  for (const Wall& wall : walls) keep_nearer(RaySegment(ox, oy, dx, dy, wall));
  for (const Pillar& pillar : pillars) keep_nearer(RayCircle(ox, oy, dx, dy, pillar));
  if (moving != nullptr) {
    // A person the laser stands inside of has stepped aside (the robot does not drive into people).
    for (const Pillar& pillar : *moving) {
      if ((origin - pillar.center).norm() > pillar.radius_meters) keep_nearer(RayCircle(ox, oy, dx, dy, pillar));
    }
  }
  return nearest;
}

// Floor plan (metres, x east, y north):
//   corridor loop, 2.5 m wide, between the outer walls and the central block [2.5, 17.5]²;
//   the block holds four rooms (walls x = 10, y = 10), each with a doorway onto the corridor;
//   the hall [20, 30] x [0, 20] east of the loop, reached through two openings in x = 20, holds
//   six pillars. Door recesses (0.3 m deep) and stubs (0.3 m) break up every corridor wall.
World MakeDemoWorld() {
  World world;

  // Outer walls, counter-clockwise from the south-west corner; recesses go outward.
  AddPolyline(world, {{0, 0}, {6, 0}, {6, -0.3}, {7, -0.3}, {7, 0}, {13, 0}, {13, -0.3}, {14, -0.3}, {14, 0}, {30, 0}});
  AddPolyline(world, {{30, 0}, {30, 15}, {30.3, 15}, {30.3, 16.5}, {30, 16.5}, {30, 20}});
  AddPolyline(world, {{30, 20},
                      {16.5, 20},
                      {16.5, 20.3},
                      {15.5, 20.3},
                      {15.5, 20},
                      {12, 20},
                      {12, 20.3},
                      {11, 20.3},
                      {11, 20},
                      {4.5, 20},
                      {4.5, 20.3},
                      {3.5, 20.3},
                      {3.5, 20},
                      {0, 20}});
  AddPolyline(
      world,
      {{0, 20}, {0, 14.5}, {-0.3, 14.5}, {-0.3, 13.5}, {0, 13.5}, {0, 10}, {-0.3, 10}, {-0.3, 9}, {0, 9}, {0, 0}});
  AddWall(world, 30, 10, 29.6, 10);  // stub into the hall

  // Wall between the east corridor and the hall, with openings at y in [3, 5.5] and [14.5, 17].
  AddWall(world, 20, 0, 20, 3);
  AddWall(world, 20, 5.5, 20, 14.5);
  AddWall(world, 20, 17, 20, 20);
  AddWall(world, 20, 8.5, 19.7, 8.5);  // stubs into the east corridor
  AddWall(world, 20, 11.5, 19.7, 11.5);
  AddWall(world, 20, 9.5, 20.4, 9.5);  // and one into the hall

  // Central block, recesses go inward, doorways are gaps between polylines.
  // South side: recess at x in [5.5, 6.5], doorway to the south-east room at x in [14, 15.2].
  AddPolyline(world, {{2.5, 2.5}, {5.5, 2.5}, {5.5, 2.8}, {6.5, 2.8}, {6.5, 2.5}, {14, 2.5}});
  AddWall(world, 15.2, 2.5, 17.5, 2.5);
  AddWall(world, 9, 2.5, 9, 2.2);
  // East side: recess at y in [6, 7], doorway to the north-east room at y in [12, 13.2].
  AddPolyline(world, {{17.5, 2.5}, {17.5, 6}, {17.2, 6}, {17.2, 7}, {17.5, 7}, {17.5, 12}});
  AddWall(world, 17.5, 13.2, 17.5, 17.5);
  AddWall(world, 17.5, 15.5, 17.8, 15.5);
  // North side: recess at x in [12.5, 13.5], doorway to the north-west room at x in [5.45, 7.05].
  AddPolyline(world, {{17.5, 17.5}, {13.5, 17.5}, {13.5, 17.2}, {12.5, 17.2}, {12.5, 17.5}, {7.05, 17.5}});
  AddWall(world, 5.45, 17.5, 2.5, 17.5);
  AddWall(world, 15, 17.5, 15, 17.8);
  AddWall(world, 9, 17.5, 9, 17.8);
  // West side: recess at y in [12, 13], doorway to the south-west room at y in [5.2, 6.8].
  AddPolyline(world, {{2.5, 17.5}, {2.5, 13}, {2.8, 13}, {2.8, 12}, {2.5, 12}, {2.5, 6.8}});
  AddWall(world, 2.5, 5.2, 2.5, 2.5);
  AddWall(world, 2.5, 15, 2.2, 15);
  AddWall(world, 2.5, 9, 2.2, 9);

  // Walls between the rooms, with inner doors.
  AddWall(world, 10, 2.5, 10, 6);
  AddWall(world, 10, 7, 10, 13);
  AddWall(world, 10, 14, 10, 17.5);
  AddWall(world, 2.5, 10, 13, 10);
  AddWall(world, 14, 10, 17.5, 10);

  // Furniture: a cabinet in the north-west room, a table in the south-west room.
  AddBox(world, 3, 15.5, 4, 16.5);
  AddBox(world, 7, 4, 8, 5);

  world.pillars = {{{21.5, 7.5}, 0.15}, {{24.0, 7.0}, 0.3},   {{26.5, 7.5}, 0.2},
                   {{25.5, 13.0}, 0.4}, {{27.5, 16.5}, 0.25}, {{24.5, 17.5}, 0.3}};
  return world;
}

namespace {

double DistanceToSegment(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (a + t * ab - p).norm();
}

}  // namespace

std::vector<Eigen::Vector2d> MakeParkPath() {
  return {{8.0, 8.0}, {52.0, 8.0}, {52.0, 32.0}, {8.0, 32.0}, {8.0, 20.0}, {44.0, 20.0}};
}

World MakeParkWorld() {
  World world;
  world.walls = {{{0.0, 0.0}, {30.0, 0.0}}, {{60.0, 10.0}, {60.0, 40.0}}};
  const std::vector<Eigen::Vector2d> path = MakeParkPath();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> x(1.0, 59.0), y(1.0, 39.0), radius(0.1, 0.5);
  for (int attempt = 0; attempt < 5000 && world.pillars.size() < 90; ++attempt) {
    // Drawn one statement each: in one argument list the order is unspecified (gcc drew y first,
    // clang x), and the park must not depend on the compiler. y first keeps gcc's park.
    const double cy = y(rng);
    const double cx = x(rng);
    const Eigen::Vector2d c(cx, cy);
    const double r = radius(rng);
    bool clear = true;
    for (std::size_t k = 0; k + 1 < path.size() && clear; ++k)
      clear = DistanceToSegment(c, path[k], path[k + 1]) >= 2.5;
    for (const Pillar& other : world.pillars)
      if (clear && (other.center - c).norm() < 3.0) clear = false;
    if (clear) world.pillars.push_back({c, r});
  }
  return world;
}

}  // namespace raslam::sim
