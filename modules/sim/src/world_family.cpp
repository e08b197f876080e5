#include "raslam/sim/world_family.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <iomanip>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>

namespace raslam::sim {
namespace {

using Box = Eigen::AlignedBox2d;
using Eigen::Vector2d;

// Shared by every kind.
constexpr double kCorridorWidthMeters = 2.0;
constexpr double kHalfCorridorMeters = kCorridorWidthMeters / 2.0;
constexpr double kDoorWidthMeters = 1.2;  // the route through a door's middle passes 0.6 m from its jambs
constexpr double kDoorJambMeters = 0.5;   // wall kept between a door and a corner or partition
constexpr double kMinLegMeters = 1e-6;    // shorter legs are dropped: they have no heading
constexpr double kMinTreeRadiusMeters = 0.1;
constexpr double kMaxTreeRadiusMeters = 0.5;
constexpr double kTreeClearanceFromRouteMeters = 1.0;  // trunk surface to the route
constexpr double kTreeClearanceFromWallsMeters = 0.5;  // trunk surface to a wall
constexpr double kMinTreeGapMeters = 1.5;              // trunk surface to trunk surface
constexpr int kTreeAttemptsPerTree = 30;

// Office.
constexpr double kMinNorthRoomDepthMeters = 5.0;
constexpr double kMaxNorthRoomDepthMeters = 7.0;
constexpr double kMinRoomWidthMeters = 6.0;
constexpr double kMaxRoomWidthMeters = 12.0;      // at least twice the minimum, see SplitIntoRooms
constexpr double kMinNorthDoorInsetMeters = 1.2;  // door middle to partition: the route's clearance
constexpr double kMaxNorthDoorInsetMeters = 2.0;
constexpr int kMinVisitedRooms = 3;
constexpr double kCoreBlockDepthMeters = 16.0;  // about one cross corridor per this much core
constexpr double kCrossCorridorJitterMeters = 1.5;

// Park.
constexpr double kMinParkPathMarginMeters = 6.0;  // boundary to the path loop
constexpr double kMaxParkPathMarginMeters = 8.0;
constexpr double kMinChamferMeters = 3.0;
constexpr double kMaxChamferMeters = 6.0;
constexpr double kMeanderLegMeters = 15.0;  // about one bend per this much path
constexpr double kMaxMeanderMeters = 2.0;
constexpr double kMinPavilionLengthMeters = 7.0;  // along the path
constexpr double kMaxPavilionLengthMeters = 10.0;
constexpr double kMinPavilionDepthMeters = 5.0;
constexpr double kMaxPavilionDepthMeters = 7.0;
constexpr double kPavilionPathOpeningMeters = 2.4;
constexpr double kPavilionSideOpeningMeters = 1.6;
constexpr double kBenchLengthMeters = 1.8;
constexpr double kBenchDepthMeters = 0.6;
constexpr double kBenchOffsetMeters = 1.8;     // path centre line to bench centre
constexpr double kBenchClearanceMeters = 1.0;  // bench corner to the route
constexpr double kMinBenchSpacingMeters = 10.0;
constexpr double kMaxBenchSpacingMeters = 18.0;
constexpr double kGateWidthMeters = 3.0;
constexpr double kParkSquareMetersPerTree = 28.0;

// Campus.
constexpr double kCampusMarginMeters = 4.0;  // boundary wall to the buildings
constexpr double kMinYardDepthMeters = 20.0;
constexpr double kMinBuildingWidthMeters = 20.0;
constexpr double kMaxBuildingWidthMeters = 24.0;
constexpr double kMinBuildingDepthMeters = 16.0;
constexpr double kMaxBuildingDepthMeters = 20.0;
constexpr double kMinBuildingGapMeters = 8.0;
constexpr double kMinBandDepthMeters = 4.0;  // rooms between the outer wall and the ring
constexpr double kMaxBandDepthMeters = 5.0;
constexpr double kMinCoreDepthMeters = 4.0;      // the block inside the ring
constexpr double kMinEntranceInsetMeters = 5.0;  // side wall to entrance middle
constexpr double kMaxEntranceInsetMeters = 7.0;
constexpr double kMinBandRoomWidthMeters = 4.0;
constexpr double kMaxBandRoomWidthMeters = 8.0;
constexpr double kMinLaneOffsetMeters = 3.0;  // building front to the yard lane
constexpr double kMaxLaneOffsetMeters = 4.0;
constexpr double kLaneEndMeters = 4.0;           // outermost entrance to the lane's end
constexpr double kMinAvenueSpacingMeters = 6.0;  // trees along the lanes
constexpr double kMaxAvenueSpacingMeters = 9.0;
constexpr double kMinAvenueOffsetMeters = 2.0;
constexpr double kMaxAvenueOffsetMeters = 3.0;
constexpr double kCampusSquareMetersPerTree = 120.0;  // scattered trees, besides the avenues
constexpr double kMaxLapMeters = 400.0;
constexpr int kMaxCampusPlanAttempts = 100;

// std::uniform_*_distribution are implementation-defined (libstdc++ and libc++ turn the same
// engine output into different numbers). These fixed formulas over std::mt19937, which the
// standard does define, make a seed name one world everywhere. Draw one value per statement:
// the order in which one expression's operands are evaluated is unspecified.
class Draws {
 public:
  explicit Draws(const WorldSpec& spec) {
    std::seed_seq sequence{static_cast<std::uint32_t>(spec.kind), spec.seed};
    engine_.seed(sequence);
  }

  /// Uniform in [low, high).
  double Uniform(double low, double high) {
    const double unit = static_cast<double>(engine_()) / 4294967296.0;  // 2^32: [0, 1)
    return low + (high - low) * unit;
  }

  /// Uniform in {low, ..., high}.
  int Integer(int low, int high) {
    const double value = std::floor(Uniform(low, high + 1.0));
    return std::min(high, static_cast<int>(value));
  }

 private:
  std::mt19937 engine_;
};

// ---------------------------------------------------------------------------------------------
// Walls and distances

struct Interval {
  double low = 0.0;
  double high = 0.0;
};

Interval Door(double middle, double width = kDoorWidthMeters) { return {middle - width / 2.0, middle + width / 2.0}; }

// [from, to] without the openings (which may come in any order).
std::vector<Interval> SolidParts(double from, double to, std::vector<Interval> openings) {
  std::sort(openings.begin(), openings.end(), [](const Interval& a, const Interval& b) { return a.low < b.low; });
  std::vector<Interval> parts;
  double start = from;
  for (const Interval& opening : openings) {
    if (opening.low > start) parts.push_back({start, std::min(opening.low, to)});
    start = std::max(start, opening.high);
  }
  if (to > start) parts.push_back({start, to});
  return parts;
}

void AddHorizontalWall(World& world, double y, double x_from, double x_to, const std::vector<Interval>& openings = {}) {
  for (const Interval& part : SolidParts(x_from, x_to, openings))
    world.walls.push_back({{part.low, y}, {part.high, y}});
}

void AddVerticalWall(World& world, double x, double y_from, double y_to, const std::vector<Interval>& openings = {}) {
  for (const Interval& part : SolidParts(y_from, y_to, openings))
    world.walls.push_back({{x, part.low}, {x, part.high}});
}

void AddBox(World& world, const Box& box) {
  AddHorizontalWall(world, box.min().y(), box.min().x(), box.max().x());
  AddHorizontalWall(world, box.max().y(), box.min().x(), box.max().x());
  AddVerticalWall(world, box.min().x(), box.min().y(), box.max().y());
  AddVerticalWall(world, box.max().x(), box.min().y(), box.max().y());
}

double DistanceToSegment(const Vector2d& p, const Vector2d& a, const Vector2d& b) {
  const Vector2d ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (a + t * ab - p).norm();
}

double DistanceToPath(const Vector2d& p, const std::vector<Vector2d>& path) {
  double nearest = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k + 1 < path.size(); ++k)
    nearest = std::min(nearest, DistanceToSegment(p, path[k], path[k + 1]));
  return nearest;
}

double DistanceToWalls(const Vector2d& p, const World& world) {
  double nearest = std::numeric_limits<double>::infinity();
  for (const Wall& wall : world.walls) nearest = std::min(nearest, DistanceToSegment(p, wall.from, wall.to));
  return nearest;
}

// Cuts [from, to] into rooms of min_width to max_width (max_width >= 2 min_width, so the rest
// after a room can always hold another); returns the boundaries, from and to included.
std::vector<double> SplitIntoRooms(double from, double to, double min_width, double max_width, Draws& draws) {
  std::vector<double> bounds{from};
  while (to - bounds.back() > max_width) {
    const double rest = to - bounds.back();
    const double width = draws.Uniform(min_width, std::min(max_width, rest - min_width));
    bounds.push_back(bounds.back() + width);
  }
  bounds.push_back(to);
  return bounds;
}

// Middle of a door somewhere along the room [from, to], clear of its corners.
double DoorMiddle(double from, double to, Draws& draws) {
  const double margin = kDoorJambMeters + kDoorWidthMeters / 2.0;
  return draws.Uniform(from + margin, to - margin);
}

// ---------------------------------------------------------------------------------------------
// Routes

void Append(std::vector<Vector2d>& lap, const Vector2d& point) {
  if (lap.empty() || (point - lap.back()).norm() > kMinLegMeters) lap.push_back(point);
}

void AppendAll(std::vector<Vector2d>& lap, const std::vector<Vector2d>& points) {
  for (const Vector2d& point : points) Append(lap, point);
}

// The closed lap driven `laps` times, every second time reversed; the laps meet at its start.
std::vector<Vector2d> DriveLaps(const std::vector<Vector2d>& lap, int laps) {
  const std::vector<Vector2d> reversed(lap.rbegin(), lap.rend());
  std::vector<Vector2d> route = lap;
  for (int k = 1; k < laps; ++k) {
    const std::vector<Vector2d>& next = k % 2 == 1 ? reversed : lap;
    route.insert(route.end(), next.begin() + 1, next.end());
  }
  return route;
}

// ---------------------------------------------------------------------------------------------
// Trees

// Trunks stay off the route and the walls, so the route keeps its clearance and no trunk is
// half inside a wall, and apart from each other, so the laser sees separate trunks.
bool TreeFits(const World& world, const std::vector<Vector2d>& lap, const std::vector<Box>& keep_out,
              const Pillar& tree) {
  const double r = tree.radius_meters;
  for (const Box& box : keep_out)
    if (box.exteriorDistance(tree.center) < r) return false;
  if (DistanceToPath(tree.center, lap) - r < kTreeClearanceFromRouteMeters) return false;
  if (DistanceToWalls(tree.center, world) - r < kTreeClearanceFromWallsMeters) return false;
  for (const Pillar& other : world.pillars)
    if ((other.center - tree.center).norm() - other.radius_meters - r < kMinTreeGapMeters) return false;
  return true;
}

bool TryPlantTree(World& world, const std::vector<Vector2d>& lap, const std::vector<Box>& keep_out,
                  const Vector2d& center, Draws& draws) {
  const double radius = draws.Uniform(kMinTreeRadiusMeters, kMaxTreeRadiusMeters);
  const Pillar tree{center, radius};
  if (!TreeFits(world, lap, keep_out, tree)) return false;
  world.pillars.push_back(tree);
  return true;
}

// Up to `count` trees at uniform positions in `region`, as many as fit in a bounded number of
// attempts.
void ScatterTrees(World& world, const std::vector<Vector2d>& lap, const Box& region, const std::vector<Box>& keep_out,
                  int count, Draws& draws) {
  int planted = 0;
  for (int attempt = 0; attempt < kTreeAttemptsPerTree * count && planted < count; ++attempt) {
    const double x = draws.Uniform(region.min().x(), region.max().x());
    const double y = draws.Uniform(region.min().y(), region.max().y());
    if (TryPlantTree(world, lap, keep_out, {x, y}, draws)) ++planted;
  }
}

// ---------------------------------------------------------------------------------------------
// Office

struct NorthRoom {
  double west_x = 0.0;
  double east_x = 0.0;
  double west_door_x = 0.0;
  double east_door_x = 0.0;
  bool visited = false;
};

// Centre lines of the cross corridors that cut the core [core_bottom, core_top] into blocks of
// about kCoreBlockDepthMeters, spaced evenly and then shifted a little.
std::vector<double> PlaceCrossCorridors(double core_bottom, double core_top, Draws& draws) {
  const double depth = core_top - core_bottom;
  const int count = std::max(1, static_cast<int>(std::floor((depth + kCorridorWidthMeters) / kCoreBlockDepthMeters)));
  std::vector<double> centers;
  for (int k = 1; k <= count; ++k) {
    const double shift = draws.Uniform(-kCrossCorridorJitterMeters, kCrossCorridorJitterMeters);
    centers.push_back(core_bottom + depth * k / (count + 1) + shift);
  }
  return centers;
}

// A block of the core between two corridors, split into rooms with one door each onto the
// corridor above or below. Doors below are allowed unless `doors_below` is false.
void AddCoreBlock(World& world, double bottom_y, double top_y, double west_x, double east_x, bool doors_below,
                  Draws& draws, std::vector<Box>& rooms) {
  std::vector<Interval> doors_top, doors_bottom;
  const std::vector<double> bounds = SplitIntoRooms(west_x, east_x, kMinRoomWidthMeters, kMaxRoomWidthMeters, draws);
  for (std::size_t k = 0; k + 1 < bounds.size(); ++k) {
    rooms.emplace_back(Vector2d(bounds[k], bottom_y), Vector2d(bounds[k + 1], top_y));
    if (k > 0) AddVerticalWall(world, bounds[k], bottom_y, top_y);
    const double middle = DoorMiddle(bounds[k], bounds[k + 1], draws);
    const int side = doors_below ? draws.Integer(0, 1) : 1;
    (side == 1 ? doors_top : doors_bottom).push_back(Door(middle));
  }
  AddHorizontalWall(world, top_y, west_x, east_x, doors_top);
  AddHorizontalWall(world, bottom_y, west_x, east_x, doors_bottom);
}

// `count` distinct indices below `n` (count <= n), marked in a vector of n flags; a partial
// Fisher-Yates shuffle with our own draws (std::shuffle's algorithm is unspecified).
std::vector<bool> ChooseSome(int n, int count, Draws& draws) {
  std::vector<int> order(n);
  for (int k = 0; k < n; ++k) order[k] = k;
  for (int k = 0; k < count; ++k) {
    const int pick = draws.Integer(k, n - 1);
    std::swap(order[k], order[pick]);
  }
  std::vector<bool> chosen(n, false);
  for (int k = 0; k < count; ++k) chosen[order[k]] = true;
  return chosen;
}

// The band of rooms between the north corridor and the north outer wall. Each room has two
// doors onto the corridor; about half are chosen for the route (at least kMinVisitedRooms),
// and get a column north of where the route crosses them; the others get a desk.
std::vector<NorthRoom> AddNorthRooms(World& world, double width, double band_y, double top_y, Draws& draws,
                                     std::vector<Box>& rooms) {
  const std::vector<double> bounds = SplitIntoRooms(0.0, width, kMinRoomWidthMeters, kMaxRoomWidthMeters, draws);
  const int count = static_cast<int>(bounds.size()) - 1;
  const std::vector<bool> visited = ChooseSome(count, std::max(kMinVisitedRooms, count / 2), draws);
  std::vector<NorthRoom> north_rooms;
  std::vector<Interval> doors;
  for (int k = 0; k < count; ++k) {
    NorthRoom room;
    room.west_x = bounds[k];
    room.east_x = bounds[k + 1];
    const double west_inset = draws.Uniform(kMinNorthDoorInsetMeters, kMaxNorthDoorInsetMeters);
    const double east_inset = draws.Uniform(kMinNorthDoorInsetMeters, kMaxNorthDoorInsetMeters);
    room.west_door_x = room.west_x + west_inset;
    room.east_door_x = room.east_x - east_inset;
    room.visited = visited[k];
    doors.push_back(Door(room.west_door_x));
    doors.push_back(Door(room.east_door_x));
    if (k > 0) AddVerticalWall(world, room.west_x, band_y, top_y);
    rooms.emplace_back(Vector2d(room.west_x, band_y), Vector2d(room.east_x, top_y));

    const double middle_x = (room.west_x + room.east_x) / 2.0;
    if (room.visited) {
      // The route crosses at mid-depth; the column stands 1 m off the north wall, at least
      // 0.9 m from the route's crossing.
      const double radius = draws.Uniform(0.15, 0.3);
      const double offset = draws.Uniform(-1.0, 1.0);
      world.pillars.push_back({{middle_x + offset, top_y - 1.0 - radius}, radius});
    } else {
      const double offset = draws.Uniform(-1.0, 1.0);
      AddBox(world,
             Box(Vector2d(middle_x + offset - 0.8, top_y - 1.3), Vector2d(middle_x + offset + 0.8, top_y - 0.5)));
    }
    north_rooms.push_back(room);
  }
  AddHorizontalWall(world, band_y, 0.0, width, doors);
  return north_rooms;
}

// The ring, counter-clockwise from the south-west corner: east along the featureless corridor,
// north, then west along the north corridor through the chosen rooms (in by the east door, out
// by the west one), and south back to the start. Corridor centre lines are 1 m from the walls.
std::vector<Vector2d> OfficeLap(double width, double north_corridor_y, double room_middle_y,
                                const std::vector<NorthRoom>& north_rooms) {
  std::vector<Vector2d> lap;
  const Vector2d start(kHalfCorridorMeters, kHalfCorridorMeters);
  Append(lap, start);
  Append(lap, {width - kHalfCorridorMeters, kHalfCorridorMeters});
  Append(lap, {width - kHalfCorridorMeters, north_corridor_y});
  for (auto room = north_rooms.rbegin(); room != north_rooms.rend(); ++room) {
    if (!room->visited) continue;
    AppendAll(lap, {{room->east_door_x, north_corridor_y},
                    {room->east_door_x, room_middle_y},
                    {room->west_door_x, room_middle_y},
                    {room->west_door_x, north_corridor_y}});
  }
  Append(lap, {kHalfCorridorMeters, north_corridor_y});
  Append(lap, start);
  return lap;
}

// Floor plan (x east, y north), every corridor 2 m wide:
//   outer walls [0, w] x [0, h]; the ring runs along the south, east and west outer walls and,
//   on the north side, in front of a band of rooms [0, w] x [h - d, h];
//   the south corridor's inner wall, y = 2, has no door over its whole w - 4 m: the featureless
//   corridor, along which only the corridor's two walls are in range;
//   the core [2, w - 2] x [2, h - d - 2] is cut by cross corridors (which open only onto the
//   east and west corridors) into blocks of rooms, each with one door.
GeneratedWorld MakeOffice(const WorldSpec& spec, Draws& draws) {
  const double w = spec.width_meters;
  const double h = spec.height_meters;
  const double north_room_depth = draws.Uniform(kMinNorthRoomDepthMeters, kMaxNorthRoomDepthMeters);
  const double band_y = h - north_room_depth;
  const double core_top_y = band_y - kCorridorWidthMeters;
  const double core_bottom_y = kCorridorWidthMeters;
  const double core_west_x = kCorridorWidthMeters;
  const double core_east_x = w - kCorridorWidthMeters;

  GeneratedWorld out;
  World& world = out.world;
  AddBox(world, Box(Vector2d(0.0, 0.0), Vector2d(w, h)));
  out.buildings.emplace_back(Vector2d(0.0, 0.0), Vector2d(w, h));

  const std::vector<double> cross_y = PlaceCrossCorridors(core_bottom_y, core_top_y, draws);
  std::vector<Interval> cross_openings;
  for (double y : cross_y) cross_openings.push_back(Door(y, kCorridorWidthMeters));
  AddVerticalWall(world, core_west_x, core_bottom_y, core_top_y, cross_openings);
  AddVerticalWall(world, core_east_x, core_bottom_y, core_top_y, cross_openings);

  // Blocks between consecutive corridors; the lowest one's south wall is the featureless wall.
  std::vector<double> block_edges{core_bottom_y};
  for (double y : cross_y) {
    block_edges.push_back(y - kHalfCorridorMeters);
    block_edges.push_back(y + kHalfCorridorMeters);
  }
  block_edges.push_back(core_top_y);
  for (std::size_t k = 0; k + 1 < block_edges.size(); k += 2) {
    AddCoreBlock(world, block_edges[k], block_edges[k + 1], core_west_x, core_east_x,
                 /*doors_below=*/k > 0, draws, out.rooms);
  }

  const std::vector<NorthRoom> north_rooms = AddNorthRooms(world, w, band_y, h, draws, out.rooms);
  const std::vector<Vector2d> lap =
      OfficeLap(w, band_y - kHalfCorridorMeters, band_y + north_room_depth / 2.0, north_rooms);
  out.lap_length_meters = PathLengthMeters(lap);
  out.route = DriveLaps(lap, spec.laps);
  return out;
}

// ---------------------------------------------------------------------------------------------
// Park

// Points from a to b (both excluded) about every kMeanderLegMeters, each pushed sideways by up to
// kMaxMeanderMeters, so the path bends like a park path rather than running ruler-straight.
void AppendMeander(std::vector<Vector2d>& lap, const Vector2d& a, const Vector2d& b, Draws& draws) {
  const Vector2d along = b - a;
  const Vector2d normal = Vector2d(-along.y(), along.x()).normalized();
  const int bends = static_cast<int>(std::floor(along.norm() / kMeanderLegMeters));
  for (int k = 1; k <= bends; ++k) {
    const double sideways = draws.Uniform(-kMaxMeanderMeters, kMaxMeanderMeters);
    Append(lap, a + along * (static_cast<double>(k) / (bends + 1)) + sideways * normal);
  }
}

// The path loop, counter-clockwise from the south-west: a rectangle `margin` inside the boundary
// with chamfered corners, meandering on the south, east and west sides and straight on the north
// side, which runs through the pavilion at y = h - margin.
std::vector<Vector2d> ParkLap(double w, double h, double margin, double chamfer, Draws& draws) {
  const double x0 = margin, x1 = w - margin, y0 = margin, y1 = h - margin;
  std::vector<Vector2d> lap;
  const Vector2d start(x0 + chamfer, y0);
  Append(lap, start);
  AppendMeander(lap, start, {x1 - chamfer, y0}, draws);
  Append(lap, {x1 - chamfer, y0});
  Append(lap, {x1, y0 + chamfer});
  AppendMeander(lap, {x1, y0 + chamfer}, {x1, y1 - chamfer}, draws);
  Append(lap, {x1, y1 - chamfer});
  Append(lap, {x1 - chamfer, y1});
  Append(lap, {x0 + chamfer, y1});
  Append(lap, {x0, y1 - chamfer});
  AppendMeander(lap, {x0, y1 - chamfer}, {x0, y0 + chamfer}, draws);
  Append(lap, {x0, y0 + chamfer});
  Append(lap, start);
  return lap;
}

// A pavilion outline on the straight north path: wide openings where the path goes in and out
// (east and west walls), and a narrower one in each of the south and north walls.
Box AddPavilion(World& world, double center_x, double path_y, Draws& draws) {
  const double length = draws.Uniform(kMinPavilionLengthMeters, kMaxPavilionLengthMeters);
  const double depth = draws.Uniform(kMinPavilionDepthMeters, kMaxPavilionDepthMeters);
  const Box box(Vector2d(center_x - length / 2.0, path_y - depth / 2.0),
                Vector2d(center_x + length / 2.0, path_y + depth / 2.0));
  const double side_margin = kDoorJambMeters + kPavilionSideOpeningMeters / 2.0;
  const double south_opening = draws.Uniform(box.min().x() + side_margin, box.max().x() - side_margin);
  const double north_opening = draws.Uniform(box.min().x() + side_margin, box.max().x() - side_margin);
  AddHorizontalWall(world, box.min().y(), box.min().x(), box.max().x(),
                    {Door(south_opening, kPavilionSideOpeningMeters)});
  AddHorizontalWall(world, box.max().y(), box.min().x(), box.max().x(),
                    {Door(north_opening, kPavilionSideOpeningMeters)});
  const Interval path_opening = Door(path_y, kPavilionPathOpeningMeters);
  AddVerticalWall(world, box.min().x(), box.min().y(), box.max().y(), {path_opening});
  AddVerticalWall(world, box.max().x(), box.min().y(), box.max().y(), {path_opening});
  return box;
}

// Corners of a bench at `center`, its long side along `along` (unit), counter-clockwise.
std::array<Vector2d, 4> BenchCorners(const Vector2d& center, const Vector2d& along) {
  const Vector2d half_length = along * (kBenchLengthMeters / 2.0);
  const Vector2d half_depth = Vector2d(-along.y(), along.x()) * (kBenchDepthMeters / 2.0);
  return {center - half_length - half_depth, center + half_length - half_depth, center + half_length + half_depth,
          center - half_length + half_depth};
}

// Whether a bench keeps kBenchClearanceMeters from the route, the pavilion and other benches.
// Checking the corners is enough for the route: a leg passing through a bench would come nearer to
// a corner than half the bench's diagonal, which is less than the clearance.
bool BenchFits(const std::array<Vector2d, 4>& corners, const std::vector<Vector2d>& lap, const Box& pavilion,
               const std::vector<Box>& benches) {
  Box bounds;
  for (const Vector2d& corner : corners) {
    if (DistanceToPath(corner, lap) < kBenchClearanceMeters) return false;
    if (pavilion.exteriorDistance(corner) < kBenchClearanceMeters) return false;
    bounds.extend(corner);
  }
  for (const Box& other : benches)
    if (other.exteriorDistance(bounds) < kBenchClearanceMeters) return false;
  return true;
}

// Benches beside the path, one every 10-18 m on a random side, where they fit.
void AddBenches(World& world, const std::vector<Vector2d>& lap, const Box& pavilion, Draws& draws) {
  std::vector<Box> benches;  // bounding boxes of those placed
  for (std::size_t k = 0; k + 1 < lap.size(); ++k) {
    const Vector2d leg = lap[k + 1] - lap[k];
    const Vector2d along = leg.normalized();
    const Vector2d left(-along.y(), along.x());
    for (double s = draws.Uniform(0.0, kMaxBenchSpacingMeters); s < leg.norm();
         s += draws.Uniform(kMinBenchSpacingMeters, kMaxBenchSpacingMeters)) {
      const double side = draws.Integer(0, 1) == 1 ? 1.0 : -1.0;
      const Vector2d center = lap[k] + s * along + side * kBenchOffsetMeters * left;
      const std::array<Vector2d, 4> corners = BenchCorners(center, along);
      if (!BenchFits(corners, lap, pavilion, benches)) continue;
      Box bounds;
      for (int i = 0; i < 4; ++i) {
        world.walls.push_back({corners[i], corners[(i + 1) % 4]});
        bounds.extend(corners[i]);
      }
      benches.push_back(bounds);
    }
  }
}

// A fence along the whole south boundary, with a gate, and along part of the west boundary.
void AddParkFence(World& world, double w, double h, Draws& draws) {
  const double gate_x = draws.Uniform(0.3 * w, 0.7 * w);
  AddHorizontalWall(world, 0.0, 0.0, w, {Door(gate_x, kGateWidthMeters)});
  const double west_length = draws.Uniform(0.4 * h, 0.8 * h);
  AddVerticalWall(world, 0.0, 0.0, west_length);
}

// Park (x east, y north) in [0, w] x [0, h]: the path loop, the pavilion on its north side,
// benches beside it, the fence, and then trees wherever they keep clear of all of those.
GeneratedWorld MakePark(const WorldSpec& spec, Draws& draws) {
  const double w = spec.width_meters;
  const double h = spec.height_meters;
  const double margin = draws.Uniform(kMinParkPathMarginMeters, kMaxParkPathMarginMeters);
  const double chamfer = draws.Uniform(kMinChamferMeters, kMaxChamferMeters);
  const std::vector<Vector2d> lap = ParkLap(w, h, margin, chamfer, draws);

  GeneratedWorld out;
  World& world = out.world;
  const double pavilion_x = draws.Uniform(w / 2.0 - 8.0, w / 2.0 + 8.0);
  const Box pavilion = AddPavilion(world, pavilion_x, h - margin, draws);
  out.buildings.push_back(pavilion);
  AddBenches(world, lap, pavilion, draws);
  AddParkFence(world, w, h, draws);

  // Trunks wholly inside the park.
  const Box park(Vector2d::Constant(kMaxTreeRadiusMeters), Vector2d(w, h) - Vector2d::Constant(kMaxTreeRadiusMeters));
  const int tree_count = static_cast<int>(w * h / kParkSquareMetersPerTree);
  ScatterTrees(world, lap, park, {pavilion}, tree_count, draws);

  out.lap_length_meters = PathLengthMeters(lap);
  out.route = DriveLaps(lap, spec.laps);
  return out;
}

// ---------------------------------------------------------------------------------------------
// Campus

// A building's own coordinates: x as in the world, v the depth from its front wall, which faces
// the yard. Buildings north of the yard grow north (inward = +1), those south of it grow south.
struct BuildingFrame {
  double front_y = 0.0;
  double inward = 1.0;

  double Y(double v) const { return front_y + inward * v; }
  Vector2d At(double x, double v) const { return {x, Y(v)}; }
  Interval YInterval(double v0, double v1) const { return {std::min(Y(v0), Y(v1)), std::max(Y(v0), Y(v1))}; }
  Box Region(double x0, double x1, double v0, double v1) const {
    const Interval y = YInterval(v0, v1);
    return Box(Vector2d(x0, y.low), Vector2d(x1, y.high));
  }
  void Horizontal(World& world, double v, double x0, double x1, const std::vector<Interval>& openings = {}) const {
    AddHorizontalWall(world, Y(v), x0, x1, openings);
  }
  void Vertical(World& world, double x, double v0, double v1, const std::vector<Interval>& openings_v = {}) const {
    std::vector<Interval> openings;
    for (const Interval& o : openings_v) openings.push_back(YInterval(o.low, o.high));
    const Interval y = YInterval(v0, v1);
    AddVerticalWall(world, x, y.low, y.high, openings);
  }
};

struct CampusBuilding {
  BuildingFrame frame;
  double west_x = 0.0;
  double east_x = 0.0;
  double depth = 0.0;
  double band_depth = 0.0;  // rooms between the front (and back) wall and the ring
  double west_entrance_x = 0.0;
  double east_entrance_x = 0.0;
};

// A band of rooms along x in [x0, x1], between depths v_wall (the outer wall) and v_ring (the
// ring's wall, where each room's door is); rooms are split at partitions.
void AddBandRooms(World& world, const BuildingFrame& frame, double x0, double x1, double v_wall, double v_ring,
                  Draws& draws, std::vector<Box>& rooms, std::vector<Interval>& doors) {
  const std::vector<double> bounds = SplitIntoRooms(x0, x1, kMinBandRoomWidthMeters, kMaxBandRoomWidthMeters, draws);
  for (std::size_t k = 0; k + 1 < bounds.size(); ++k) {
    if (k > 0) frame.Vertical(world, bounds[k], v_wall, v_ring);
    rooms.push_back(frame.Region(bounds[k], bounds[k + 1], v_wall, v_ring));
    doors.push_back(Door(DoorMiddle(bounds[k], bounds[k + 1], draws)));
  }
}

// Building in its frame, x in [x0, x1], v in [0, D], band depth b:
//   outer walls, the front one with two 2 m entrances at the entrance x;
//   a band of rooms along the front, v in [0, b], crossed by the two entrance passages, and one
//   along the back, v in [D - b, D], each room with a door onto the ring;
//   the ring corridor: [x0, x1] x [b, D - b] around the core [x0 + 2, x1 - 2] x [b + 2, D - b - 2],
//   whose two rooms have a door each onto the ring.
void AddRingBuilding(World& world, const CampusBuilding& building, Draws& draws, std::vector<Box>& rooms) {
  const BuildingFrame& frame = building.frame;
  const double x0 = building.west_x, x1 = building.east_x;
  const double d = building.depth, b = building.band_depth;
  const Interval west_passage = Door(building.west_entrance_x, kCorridorWidthMeters);
  const Interval east_passage = Door(building.east_entrance_x, kCorridorWidthMeters);

  frame.Horizontal(world, 0.0, x0, x1, {west_passage, east_passage});
  frame.Horizontal(world, d, x0, x1);
  frame.Vertical(world, x0, 0.0, d);
  frame.Vertical(world, x1, 0.0, d);

  // Front band: rooms on both sides of and between the passages.
  std::vector<Interval> front_openings{west_passage, east_passage};
  for (const Interval& passage : {west_passage, east_passage}) {
    frame.Vertical(world, passage.low, 0.0, b);
    frame.Vertical(world, passage.high, 0.0, b);
  }
  for (const Interval& span : SolidParts(x0, x1, {west_passage, east_passage}))
    AddBandRooms(world, frame, span.low, span.high, 0.0, b, draws, rooms, front_openings);
  frame.Horizontal(world, b, x0, x1, front_openings);

  std::vector<Interval> back_doors;
  AddBandRooms(world, frame, x0, x1, d, d - b, draws, rooms, back_doors);
  frame.Horizontal(world, d - b, x0, x1, back_doors);

  // Core: two rooms, one door each, in the front or back wall.
  const double core_x0 = x0 + kCorridorWidthMeters, core_x1 = x1 - kCorridorWidthMeters;
  const double core_v0 = b + kCorridorWidthMeters, core_v1 = d - b - kCorridorWidthMeters;
  const double split = draws.Uniform(0.4 * core_x0 + 0.6 * core_x1, 0.6 * core_x0 + 0.4 * core_x1);
  std::vector<Interval> core_front, core_back;
  for (const Interval& room : {Interval{core_x0, split}, Interval{split, core_x1}}) {
    rooms.push_back(frame.Region(room.low, room.high, core_v0, core_v1));
    const double middle = DoorMiddle(room.low, room.high, draws);
    (draws.Integer(0, 1) == 1 ? core_front : core_back).push_back(Door(middle));
  }
  frame.Horizontal(world, core_v0, core_x0, core_x1, core_front);
  frame.Horizontal(world, core_v1, core_x0, core_x1, core_back);
  frame.Vertical(world, core_x0, core_v0, core_v1);
  frame.Vertical(world, core_x1, core_v0, core_v1);
  frame.Vertical(world, split, core_v0, core_v1);
}

// The visit for a lane driven west to east: from the lane in at the west entrance, west along the
// ring's front stretch, round the back, along the front to the east entrance and out. Driven
// east to west, the same visit reversed goes round the other way.
std::vector<Vector2d> BuildingVisit(const CampusBuilding& building, double lane_v) {
  const BuildingFrame& frame = building.frame;
  const double front_v = building.band_depth + kHalfCorridorMeters;
  const double back_v = building.depth - building.band_depth - kHalfCorridorMeters;
  const double west_x = building.west_x + kHalfCorridorMeters;
  const double east_x = building.east_x - kHalfCorridorMeters;
  return {frame.At(building.west_entrance_x, lane_v),
          frame.At(building.west_entrance_x, front_v),
          frame.At(west_x, front_v),
          frame.At(west_x, back_v),
          frame.At(east_x, back_v),
          frame.At(east_x, front_v),
          frame.At(building.east_entrance_x, front_v),
          frame.At(building.east_entrance_x, lane_v)};
}

// The x extents of `count` buildings in a row within [x_from, x_to], west to east, at least
// kMinBuildingGapMeters apart; the spare width is shared out at random.
std::vector<Interval> PlaceRow(int count, double x_from, double x_to, Draws& draws) {
  std::vector<double> widths;
  double spare = x_to - x_from - (count - 1) * kMinBuildingGapMeters;
  for (int k = 0; k < count; ++k) {
    const double width = draws.Uniform(kMinBuildingWidthMeters, kMaxBuildingWidthMeters);
    widths.push_back(width);
    spare -= width;
  }
  std::vector<double> shares;
  double share_sum = 0.0;
  for (int k = 0; k <= count; ++k) {
    const double share = draws.Uniform(0.0, 1.0);
    shares.push_back(share);
    share_sum += share;
  }
  std::vector<Interval> row;
  double x = x_from;
  for (int k = 0; k < count; ++k) {
    x += spare * shares[k] / share_sum + (k > 0 ? kMinBuildingGapMeters : 0.0);
    row.push_back({x, x + widths[k]});
    x += widths[k];
  }
  return row;
}

// A row of buildings whose fronts are at front_y, growing inward (+1 north, -1 south).
std::vector<CampusBuilding> PlanRow(int count, double w, double front_y, double inward, double depth, Draws& draws) {
  std::vector<CampusBuilding> buildings;
  for (const Interval& span : PlaceRow(count, kCampusMarginMeters, w - kCampusMarginMeters, draws)) {
    CampusBuilding building;
    building.frame = {front_y, inward};
    building.west_x = span.low;
    building.east_x = span.high;
    building.depth = depth;
    const double max_band = std::min(kMaxBandDepthMeters, (depth - kMinCoreDepthMeters) / 2.0 - kCorridorWidthMeters);
    building.band_depth = draws.Uniform(kMinBandDepthMeters, max_band);
    const double west_inset = draws.Uniform(kMinEntranceInsetMeters, kMaxEntranceInsetMeters);
    const double east_inset = draws.Uniform(kMinEntranceInsetMeters, kMaxEntranceInsetMeters);
    building.west_entrance_x = span.low + west_inset;
    building.east_entrance_x = span.high - east_inset;
    buildings.push_back(building);
  }
  return buildings;
}

// Trees lining a lane from a to b on both sides, every 6-9 m, where they fit.
void PlantAvenue(World& world, const std::vector<Vector2d>& lap, const Vector2d& a, const Vector2d& b,
                 const std::vector<Box>& keep_out, Draws& draws) {
  const Vector2d along = (b - a).normalized();
  const Vector2d left(-along.y(), along.x());
  for (double side : {1.0, -1.0}) {
    for (double s = draws.Uniform(0.0, kMaxAvenueSpacingMeters); s < (b - a).norm();
         s += draws.Uniform(kMinAvenueSpacingMeters, kMaxAvenueSpacingMeters)) {
      const double offset = draws.Uniform(kMinAvenueOffsetMeters, kMaxAvenueOffsetMeters);
      TryPlantTree(world, lap, keep_out, a + s * along + side * offset * left, draws);
    }
  }
}

// Where the campus's buildings stand and the lap through them.
struct CampusPlan {
  std::vector<CampusBuilding> buildings;  // the north row west to east, then the south row
  Vector2d lane_north_west, lane_north_east, lane_south_west, lane_south_east;  // lane ends
  std::vector<Vector2d> lap;
};

// A row of one or two buildings along the north and one along the south (three at most), fronts
// facing the yard between them. Two lanes cross the yard, one in front of each row, joined at
// their ends into a loop. The lap: north along the west end, east along the north lane into each
// north building, south along the east end, west along the south lane into each south building.
CampusPlan PlanCampus(double w, double h, Draws& draws) {
  const double max_depth =
      std::min(kMaxBuildingDepthMeters, (h - 2.0 * kCampusMarginMeters - kMinYardDepthMeters) / 2.0);
  const double north_depth = draws.Uniform(kMinBuildingDepthMeters, max_depth);
  const double south_depth = draws.Uniform(kMinBuildingDepthMeters, max_depth);
  const int north_count = draws.Integer(1, 2);
  const int south_count = north_count == 2 ? 1 : draws.Integer(1, 2);
  const double north_front_y = h - kCampusMarginMeters - north_depth;
  const double south_front_y = kCampusMarginMeters + south_depth;
  const std::vector<CampusBuilding> north = PlanRow(north_count, w, north_front_y, 1.0, north_depth, draws);
  const std::vector<CampusBuilding> south = PlanRow(south_count, w, south_front_y, -1.0, south_depth, draws);
  const double north_lane_offset = draws.Uniform(kMinLaneOffsetMeters, kMaxLaneOffsetMeters);
  const double south_lane_offset = draws.Uniform(kMinLaneOffsetMeters, kMaxLaneOffsetMeters);

  CampusPlan plan;
  plan.buildings = north;
  plan.buildings.insert(plan.buildings.end(), south.begin(), south.end());
  double west_x = w, east_x = 0.0;
  for (const CampusBuilding& building : plan.buildings) {
    west_x = std::min(west_x, building.west_entrance_x - kLaneEndMeters);
    east_x = std::max(east_x, building.east_entrance_x + kLaneEndMeters);
  }
  plan.lane_north_west = {west_x, north_front_y - north_lane_offset};
  plan.lane_north_east = {east_x, north_front_y - north_lane_offset};
  plan.lane_south_west = {west_x, south_front_y + south_lane_offset};
  plan.lane_south_east = {east_x, south_front_y + south_lane_offset};

  Append(plan.lap, plan.lane_south_west);
  Append(plan.lap, plan.lane_north_west);
  for (const CampusBuilding& building : north) AppendAll(plan.lap, BuildingVisit(building, -north_lane_offset));
  Append(plan.lap, plan.lane_north_east);
  Append(plan.lap, plan.lane_south_east);
  for (auto building = south.rbegin(); building != south.rend(); ++building) {
    const std::vector<Vector2d> visit = BuildingVisit(*building, -south_lane_offset);
    AppendAll(plan.lap, std::vector<Vector2d>(visit.rbegin(), visit.rend()));
  }
  Append(plan.lap, plan.lane_south_west);
  return plan;
}

// Campus (x east, y north) in [0, w] x [0, h] inside a boundary wall: the planned buildings, then
// trees along the lanes and about the yard.
GeneratedWorld MakeCampus(const WorldSpec& spec, Draws& draws) {
  const double w = spec.width_meters;
  const double h = spec.height_meters;
  // Three large buildings spread over the widest, deepest campus could make a lap of up to about
  // 450 m; a plan whose lap is longer than kMaxLapMeters is drawn again. The shortest lap a plan
  // can have (two small buildings facing each other across the narrowest yard) is about 160 m.
  CampusPlan plan = PlanCampus(w, h, draws);
  for (int attempt = 1; PathLengthMeters(plan.lap) > kMaxLapMeters; ++attempt) {
    if (attempt == kMaxCampusPlanAttempts) {
      throw std::logic_error("MakeWorld: no campus plan with a lap under 400 m for " + std::to_string(w) + " x " +
                             std::to_string(h) + " m");
    }
    plan = PlanCampus(w, h, draws);
  }

  GeneratedWorld out;
  World& world = out.world;
  AddBox(world, Box(Vector2d(0.0, 0.0), Vector2d(w, h)));
  double built_area = 0.0;
  for (const CampusBuilding& building : plan.buildings) {
    AddRingBuilding(world, building, draws, out.rooms);
    out.buildings.push_back(building.frame.Region(building.west_x, building.east_x, 0.0, building.depth));
    built_area += out.buildings.back().volume();
  }

  PlantAvenue(world, plan.lap, plan.lane_north_west, plan.lane_north_east, out.buildings, draws);
  PlantAvenue(world, plan.lap, plan.lane_south_west, plan.lane_south_east, out.buildings, draws);
  PlantAvenue(world, plan.lap, plan.lane_south_west, plan.lane_north_west, out.buildings, draws);
  PlantAvenue(world, plan.lap, plan.lane_south_east, plan.lane_north_east, out.buildings, draws);
  const int scattered = static_cast<int>((w * h - built_area) / kCampusSquareMetersPerTree);
  ScatterTrees(world, plan.lap, Box(Vector2d(0.0, 0.0), Vector2d(w, h)), out.buildings, scattered, draws);

  out.lap_length_meters = PathLengthMeters(plan.lap);
  out.route = DriveLaps(plan.lap, spec.laps);
  return out;
}

// ---------------------------------------------------------------------------------------------

void Validate(const WorldSpec& spec) {
  const SizeRange range = SizeRangeOf(spec.kind);  // throws for a kind that is not a WorldKind
  const auto check = [&spec](double value, double low, double high, const char* field) {
    if (value >= low && value <= high) return;  // written so that NaN fails
    std::ostringstream message;
    message << "WorldSpec::" << field << " must be in [" << low << ", " << high << "] for " << WorldKindName(spec.kind)
            << ", got " << value;
    throw std::invalid_argument(message.str());
  };
  check(spec.width_meters, range.min_width_meters, range.max_width_meters, "width_meters");
  check(spec.height_meters, range.min_height_meters, range.max_height_meters, "height_meters");
  if (spec.laps < 2) {
    throw std::invalid_argument("WorldSpec::laps must be at least 2 (the loop is driven forward and reversed), got " +
                                std::to_string(spec.laps));
  }
}

std::string Describe(const WorldSpec& spec, const GeneratedWorld& generated) {
  std::ostringstream line;
  line << std::fixed << std::setprecision(1) << WorldKindName(spec.kind) << " seed " << spec.seed << ", "
       << spec.width_meters << " x " << spec.height_meters << " m: lap " << generated.lap_length_meters << " m, "
       << spec.laps << " laps, route " << PathLengthMeters(generated.route) << " m; walls "
       << generated.world.walls.size() << ", pillars " << generated.world.pillars.size() << ", rooms "
       << generated.rooms.size() << ", buildings " << generated.buildings.size();
  return line.str();
}

}  // namespace

SizeRange SizeRangeOf(WorldKind kind) {
  switch (kind) {
    case WorldKind::kOffice:
      return {45.0, 80.0, 40.0, 80.0};
    case WorldKind::kPark:
      return {60.0, 100.0, 60.0, 100.0};
    case WorldKind::kCampus:
      return {70.0, 100.0, 60.0, 80.0};
  }
  throw std::invalid_argument("WorldSpec::kind is not a WorldKind: " + std::to_string(static_cast<int>(kind)));
}

const char* WorldKindName(WorldKind kind) {
  switch (kind) {
    case WorldKind::kOffice:
      return "office";
    case WorldKind::kPark:
      return "park";
    case WorldKind::kCampus:
      return "campus";
  }
  throw std::invalid_argument("WorldSpec::kind is not a WorldKind: " + std::to_string(static_cast<int>(kind)));
}

GeneratedWorld MakeWorld(const WorldSpec& spec) {
  Validate(spec);
  Draws draws(spec);
  GeneratedWorld generated;
  switch (spec.kind) {
    case WorldKind::kOffice:
      generated = MakeOffice(spec, draws);
      break;
    case WorldKind::kPark:
      generated = MakePark(spec, draws);
      break;
    case WorldKind::kCampus:
      generated = MakeCampus(spec, draws);
      break;
  }
  generated.description = Describe(spec, generated);
  return generated;
}

double PathLengthMeters(const std::vector<Eigen::Vector2d>& route) {
  double length = 0.0;
  for (std::size_t k = 0; k + 1 < route.size(); ++k) length += (route[k + 1] - route[k]).norm();
  return length;
}

}  // namespace raslam::sim
