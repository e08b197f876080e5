#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "raslam/sim/simulator.hpp"
#include "raslam/sim/world_family.hpp"

namespace raslam::sim {
namespace {

using Box = Eigen::AlignedBox2d;
using Eigen::Vector2d;

constexpr double kRequiredClearanceMeters = 0.4;
constexpr double kOnWallMeters = 1e-6;
constexpr double kSameWaypointMeters = 1e-9;

// Every kind at the four corners of its size range and in the middle, each with its own seed;
// the middle one drives three laps (forward, reversed, forward).
std::vector<WorldSpec> SpecsOf(WorldKind kind) {
  const SizeRange r = SizeRangeOf(kind);
  const double mid_w = (r.min_width_meters + r.max_width_meters) / 2.0;
  const double mid_h = (r.min_height_meters + r.max_height_meters) / 2.0;
  return {{kind, 1, r.min_width_meters, r.min_height_meters, 2},
          {kind, 2, r.max_width_meters, r.max_height_meters, 2},
          {kind, 3, r.min_width_meters, r.max_height_meters, 2},
          {kind, 4, r.max_width_meters, r.min_height_meters, 2},
          {kind, 5, mid_w, mid_h, 3},
          {kind, 6, mid_w, mid_h, 2}};
}

std::vector<WorldSpec> AllSpecs() {
  std::vector<WorldSpec> all;
  for (WorldKind kind : {WorldKind::kOffice, WorldKind::kPark, WorldKind::kCampus}) {
    const std::vector<WorldSpec> specs = SpecsOf(kind);
    all.insert(all.end(), specs.begin(), specs.end());
  }
  return all;
}

double DistanceToSegment(const Vector2d& p, const Vector2d& a, const Vector2d& b) {
  const Vector2d ab = b - a;
  const double s = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (p - (a + s * ab)).norm();
}

double DistanceToWalls(const World& world, const Vector2d& p) {
  double nearest = std::numeric_limits<double>::infinity();
  for (const Wall& wall : world.walls) nearest = std::min(nearest, DistanceToSegment(p, wall.from, wall.to));
  return nearest;
}

// Distance to the nearest wall or pillar surface.
double Clearance(const World& world, const Vector2d& p) {
  double nearest = DistanceToWalls(world, p);
  for (const Pillar& pillar : world.pillars)
    nearest = std::min(nearest, (p - pillar.center).norm() - pillar.radius_meters);
  return nearest;
}

bool OnWall(const World& world, const Vector2d& p) { return DistanceToWalls(world, p) < kOnWallMeters; }

// Points every `step` metres along each leg, both ends included.
std::vector<Vector2d> Sample(const std::vector<Vector2d>& path, double step) {
  std::vector<Vector2d> samples;
  for (std::size_t k = 0; k + 1 < path.size(); ++k) {
    const Vector2d leg = path[k + 1] - path[k];
    const int count = std::max(1, static_cast<int>(std::ceil(leg.norm() / step)));
    for (int i = 0; i < count; ++i) samples.push_back(path[k] + leg * (static_cast<double>(i) / count));
  }
  if (!path.empty()) samples.push_back(path.back());
  return samples;
}

// The route cut where it comes back to its first waypoint.
std::vector<std::vector<Vector2d>> SplitIntoLaps(const std::vector<Vector2d>& route) {
  std::vector<std::vector<Vector2d>> laps;
  std::vector<Vector2d> lap{route.front()};
  for (std::size_t k = 1; k < route.size(); ++k) {
    lap.push_back(route[k]);
    if ((route[k] - route.front()).norm() < kSameWaypointMeters) {
      laps.push_back(lap);
      lap = {route[k]};
    }
  }
  if (lap.size() > 1) laps.push_back(lap);
  return laps;
}

// A pass through a box: where the route crossed its boundary going in and coming out.
struct Passage {
  Vector2d in;
  Vector2d out;
};

std::vector<Passage> PassagesThrough(const Box& box, const std::vector<Vector2d>& path) {
  const std::vector<Vector2d> samples = Sample(path, 0.01);
  std::vector<Passage> passages;
  bool inside = box.contains(samples.front());
  Passage current{samples.front(), samples.front()};
  for (std::size_t k = 1; k < samples.size(); ++k) {
    const bool now = box.contains(samples[k]);
    if (now && !inside) current.in = samples[k];
    if (!now && inside) {
      current.out = samples[k - 1];
      passages.push_back(current);
    }
    inside = now;
  }
  return passages;
}

// Whether the crossing points of a passage are different openings: they are on different sides
// of the box, or a wall lies on its side between them.
bool ThroughTwoOpenings(const World& world, const Box& box, const Passage& passage) {
  // 0, 1: the west and east sides, 2, 3: the south and north ones.
  const auto side_of = [&box](const Vector2d& p) {
    const Vector2d d_min = p - box.min(), d_max = box.max() - p;
    const double distances[4] = {d_min.x(), d_max.x(), d_min.y(), d_max.y()};
    return static_cast<int>(std::min_element(distances, distances + 4) - distances);
  };
  const int side = side_of(passage.in);
  if (side_of(passage.out) != side) return true;
  for (Vector2d p : Sample({passage.in, passage.out}, 0.02)) {
    p[side / 2] = side % 2 == 0 ? box.min()[side / 2] : box.max()[side / 2];  // onto the side
    if (OnWall(world, p)) return true;
  }
  return false;
}

// Fraction of the box's outline, sampled every 5 cm, that lies on a wall.
double WalledFraction(const World& world, const Box& box) {
  const Vector2d a = box.min(), c = box.max(), b(c.x(), a.y()), d(a.x(), c.y());
  const std::vector<Vector2d> outline = Sample({a, b, c, d, a}, 0.05);
  const auto walled =
      std::count_if(outline.begin(), outline.end(), [&world](const Vector2d& p) { return OnWall(world, p); });
  return static_cast<double>(walled) / outline.size();
}

// Boxes the first lap goes into by one opening and out by another, in a walled outline
// (at least 60 % of it wall).
int BoxesPassedThroughTwoOpenings(const World& world, const std::vector<Box>& boxes, const std::vector<Vector2d>& lap) {
  int count = 0;
  for (const Box& box : boxes) {
    if (WalledFraction(world, box) < 0.6) continue;
    const std::vector<Passage> passages = PassagesThrough(box, lap);
    if (std::any_of(passages.begin(), passages.end(),
                    [&](const Passage& p) { return ThroughTwoOpenings(world, box, p); }))
      ++count;
  }
  return count;
}

// ---------------------------------------------------------------------------------------------
// Every kind

TEST(WorldFamily, RoutesKeepFortyCentimetresFromEverySurface) {
  for (const WorldSpec& spec : AllSpecs()) {
    const GeneratedWorld generated = MakeWorld(spec);
    double nearest = std::numeric_limits<double>::infinity();
    for (const Vector2d& p : Sample(generated.route, 0.1)) nearest = std::min(nearest, Clearance(generated.world, p));
    EXPECT_GE(nearest, kRequiredClearanceMeters) << generated.description;
  }
}

TEST(WorldFamily, DrivesLapsOfOneHundredFiftyToFourHundredMetres) {
  for (const WorldSpec& spec : AllSpecs()) {
    const GeneratedWorld generated = MakeWorld(spec);
    const auto laps = SplitIntoLaps(generated.route);
    ASSERT_EQ(static_cast<int>(laps.size()), spec.laps) << generated.description;
    for (const auto& lap : laps) {
      EXPECT_GE(PathLengthMeters(lap), 150.0) << generated.description;
      EXPECT_LE(PathLengthMeters(lap), 400.0) << generated.description;
      EXPECT_NEAR(PathLengthMeters(lap), generated.lap_length_meters, 1e-6) << generated.description;
    }
  }
}

TEST(WorldFamily, DrivesEverySecondLapInReverse) {
  for (const WorldSpec& spec : AllSpecs()) {
    const GeneratedWorld generated = MakeWorld(spec);
    const auto laps = SplitIntoLaps(generated.route);
    ASSERT_GE(laps.size(), 2u) << generated.description;
    for (std::size_t k = 1; k < laps.size(); ++k) {
      std::vector<Vector2d> expected = laps[0];
      if (k % 2 == 1) std::reverse(expected.begin(), expected.end());
      ASSERT_EQ(laps[k].size(), expected.size()) << generated.description;
      for (std::size_t i = 0; i < expected.size(); ++i)
        EXPECT_LT((laps[k][i] - expected[i]).norm(), 1e-9) << generated.description << " lap " << k;
    }
    // And so some leg of the second lap is an earlier leg driven backwards.
    const auto& first = laps[0];
    const auto& second = laps[1];
    EXPECT_LT((second[0] - first[first.size() - 1]).norm() + (second[1] - first[first.size() - 2]).norm(), 1e-9);
  }
}

TEST(WorldFamily, ConsecutiveWaypointsDiffer) {
  for (const WorldSpec& spec : AllSpecs()) {
    const GeneratedWorld generated = MakeWorld(spec);
    for (std::size_t k = 0; k + 1 < generated.route.size(); ++k)
      ASSERT_GT((generated.route[k + 1] - generated.route[k]).norm(), 0.05) << generated.description;
  }
}

TEST(WorldFamily, FillsTheRequestedSize) {
  for (const WorldSpec& spec : AllSpecs()) {
    const GeneratedWorld generated = MakeWorld(spec);
    Box extent;
    for (const Wall& wall : generated.world.walls) {
      extent.extend(wall.from);
      extent.extend(wall.to);
    }
    for (const Pillar& pillar : generated.world.pillars) {
      extent.extend(pillar.center - Vector2d::Constant(pillar.radius_meters));
      extent.extend(pillar.center + Vector2d::Constant(pillar.radius_meters));
    }
    for (const Vector2d& p : generated.route) extent.extend(p);
    const Box requested(Vector2d(0.0, 0.0), Vector2d(spec.width_meters, spec.height_meters));
    EXPECT_TRUE(requested.contains(extent)) << generated.description;
    EXPECT_GE(extent.sizes().x(), 0.95 * spec.width_meters) << generated.description;
    EXPECT_GE(extent.sizes().y(), 0.95 * spec.height_meters) << generated.description;
  }
}

TEST(WorldFamily, SameSpecGivesTheSameWorldAndRoute) {
  for (const WorldSpec& spec : AllSpecs()) {
    const GeneratedWorld a = MakeWorld(spec);
    const GeneratedWorld b = MakeWorld(spec);
    ASSERT_EQ(a.world.walls.size(), b.world.walls.size());
    for (std::size_t k = 0; k < a.world.walls.size(); ++k) {
      EXPECT_EQ(a.world.walls[k].from, b.world.walls[k].from);
      EXPECT_EQ(a.world.walls[k].to, b.world.walls[k].to);
    }
    ASSERT_EQ(a.world.pillars.size(), b.world.pillars.size());
    for (std::size_t k = 0; k < a.world.pillars.size(); ++k) {
      EXPECT_EQ(a.world.pillars[k].center, b.world.pillars[k].center);
      EXPECT_EQ(a.world.pillars[k].radius_meters, b.world.pillars[k].radius_meters);
    }
    EXPECT_EQ(a.route, b.route);
    EXPECT_EQ(a.description, b.description);
  }
}

TEST(WorldFamily, AnotherSeedGivesAnotherWorld) {
  for (const WorldSpec& spec : AllSpecs()) {
    WorldSpec other = spec;
    other.seed = spec.seed + 100;
    const GeneratedWorld a = MakeWorld(spec);
    const GeneratedWorld b = MakeWorld(other);
    const bool same_walls = a.world.walls.size() == b.world.walls.size() &&
                            std::equal(a.world.walls.begin(), a.world.walls.end(), b.world.walls.begin(),
                                       [](const Wall& p, const Wall& q) { return p.from == q.from && p.to == q.to; });
    EXPECT_FALSE(same_walls) << a.description;
    EXPECT_NE(a.route, b.route) << a.description;
  }
}

void ExpectRejected(const WorldSpec& spec, const std::string& field) {
  try {
    MakeWorld(spec);
    ADD_FAILURE() << "accepted a bad " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

TEST(WorldFamily, RejectsInvalidSpecsNamingTheField) {
  for (WorldKind kind : {WorldKind::kOffice, WorldKind::kPark, WorldKind::kCampus}) {
    const SizeRange range = SizeRangeOf(kind);
    const WorldSpec good{kind, 1, range.min_width_meters, range.min_height_meters, 2};
    EXPECT_NO_THROW(MakeWorld(good));
    WorldSpec spec = good;
    spec.width_meters = range.min_width_meters - 1.0;
    ExpectRejected(spec, "width_meters");
    spec.width_meters = range.max_width_meters + 1.0;
    ExpectRejected(spec, "width_meters");
    spec.width_meters = std::nan("");
    ExpectRejected(spec, "width_meters");
    spec = good;
    spec.height_meters = range.min_height_meters - 1.0;
    ExpectRejected(spec, "height_meters");
    spec.height_meters = std::numeric_limits<double>::infinity();
    ExpectRejected(spec, "height_meters");
    spec = good;
    spec.laps = 1;
    ExpectRejected(spec, "laps");
  }
  WorldSpec spec;
  spec.kind = static_cast<WorldKind>(7);
  ExpectRejected(spec, "kind");
}

TEST(WorldFamily, PathLengthSumsTheLegs) {
  EXPECT_EQ(PathLengthMeters({}), 0.0);
  EXPECT_EQ(PathLengthMeters({{1.0, 2.0}}), 0.0);
  // A 3-4-5 triangle's legs and back along the x axis: 3 + 4 + 5.
  EXPECT_NEAR(PathLengthMeters({{0.0, 0.0}, {3.0, 0.0}, {3.0, 4.0}, {0.0, 0.0}}), 12.0, 1e-12);
}

// ---------------------------------------------------------------------------------------------
// Office

// Longest stretch of any straight leg along which the perpendicular rays to both sides keep the
// same range (both walls run on without a gap, a side corridor or a pillar), in metres.
double LongestStretchWithoutOpening(const World& world, const std::vector<Vector2d>& path) {
  constexpr double kStepMeters = 0.1;
  double longest = 0.0;
  for (std::size_t k = 0; k + 1 < path.size(); ++k) {
    const Vector2d leg = path[k + 1] - path[k];
    const double heading = std::atan2(leg.y(), leg.x());
    double run_start_left = -1.0, run_start_right = -1.0, run = 0.0;
    for (const Vector2d& p : Sample({path[k], path[k + 1]}, kStepMeters)) {
      const auto left = world.CastRay(p, heading + M_PI / 2.0, 3.0);
      const auto right = world.CastRay(p, heading - M_PI / 2.0, 3.0);
      const bool walled = left && right;
      if (walled && std::abs(*left - run_start_left) < 0.01 && std::abs(*right - run_start_right) < 0.01) {
        run += kStepMeters;
      } else {
        run = 0.0;
        run_start_left = walled ? *left : -1.0;
        run_start_right = walled ? *right : -1.0;
      }
      longest = std::max(longest, run);
    }
  }
  return longest;
}

TEST(OfficeWorld, HasAFortyMetreCorridorWithoutAnOpening) {
  for (const WorldSpec& spec : SpecsOf(WorldKind::kOffice)) {
    const GeneratedWorld generated = MakeWorld(spec);
    const auto laps = SplitIntoLaps(generated.route);
    EXPECT_GE(LongestStretchWithoutOpening(generated.world, laps[0]), 40.0) << generated.description;
  }
}

TEST(OfficeWorld, RouteGoesThroughRoomsInByOneDoorAndOutByAnother) {
  for (const WorldSpec& spec : SpecsOf(WorldKind::kOffice)) {
    const GeneratedWorld generated = MakeWorld(spec);
    const auto laps = SplitIntoLaps(generated.route);
    EXPECT_GE(BoxesPassedThroughTwoOpenings(generated.world, generated.rooms, laps[0]), 3) << generated.description;
  }
}

TEST(OfficeWorld, HasWalledRoomsAndSomePillars) {
  for (const WorldSpec& spec : SpecsOf(WorldKind::kOffice)) {
    const GeneratedWorld generated = MakeWorld(spec);
    const auto walled = std::count_if(generated.rooms.begin(), generated.rooms.end(),
                                      [&](const Box& room) { return WalledFraction(generated.world, room) > 0.7; });
    EXPECT_GE(walled, 8) << generated.description;
    EXPECT_GE(generated.world.pillars.size(), 3u) << generated.description;
  }
}

// ---------------------------------------------------------------------------------------------
// Park

struct ReturnCounts {
  int trees = 0;
  int walls = 0;
};

// Casts the simulator's default laser (180 beams over the half plane ahead, 30 m) from a point
// every metre of the path, facing along its leg, and sorts the returns by what they hit: a
// pillar when the hit point lies on a pillar's circle.
ReturnCounts CountReturns(const World& world, const std::vector<Vector2d>& path) {
  const LaserModelOptions laser;
  ReturnCounts counts;
  for (std::size_t k = 0; k + 1 < path.size(); ++k) {
    const Vector2d leg = path[k + 1] - path[k];
    const double heading = std::atan2(leg.y(), leg.x());
    const std::vector<Vector2d> points = Sample({path[k], path[k + 1]}, 1.0);
    for (std::size_t i = 0; i + 1 < points.size(); ++i) {
      for (int beam = 0; beam < laser.beam_count; ++beam) {
        const double angle = heading + laser.angle_min_radians + beam * laser.angle_increment_radians;
        const auto range = world.CastRay(points[i], angle, laser.max_range_meters);
        if (!range) continue;
        const Vector2d hit = points[i] + *range * Vector2d(std::cos(angle), std::sin(angle));
        const bool tree = std::any_of(world.pillars.begin(), world.pillars.end(), [&](const Pillar& p) {
          return std::abs((hit - p.center).norm() - p.radius_meters) < 1e-6;
        });
        ++(tree ? counts.trees : counts.walls);
      }
    }
  }
  return counts;
}

TEST(ParkWorld, TreesGiveAboutHalfOfTheLaserReturns) {
  for (const WorldSpec& spec : SpecsOf(WorldKind::kPark)) {
    const GeneratedWorld generated = MakeWorld(spec);
    const ReturnCounts counts = CountReturns(generated.world, SplitIntoLaps(generated.route)[0]);
    const double tree_fraction = static_cast<double>(counts.trees) / (counts.trees + counts.walls);
    EXPECT_GE(tree_fraction, 0.35) << generated.description;
    EXPECT_LE(tree_fraction, 0.65) << generated.description;
  }
}

TEST(ParkWorld, TreeRadiiAreTenToFiftyCentimetres) {
  for (const WorldSpec& spec : SpecsOf(WorldKind::kPark)) {
    const GeneratedWorld generated = MakeWorld(spec);
    EXPECT_GE(generated.world.pillars.size(), 60u) << generated.description;
    for (const Pillar& tree : generated.world.pillars) {
      EXPECT_GE(tree.radius_meters, 0.1) << generated.description;
      EXPECT_LE(tree.radius_meters, 0.5) << generated.description;
    }
  }
}

TEST(ParkWorld, PathRunsThroughThePavilion) {
  for (const WorldSpec& spec : SpecsOf(WorldKind::kPark)) {
    const GeneratedWorld generated = MakeWorld(spec);
    ASSERT_EQ(generated.buildings.size(), 1u) << generated.description;
    const Box& pavilion = generated.buildings[0];
    EXPECT_LT(pavilion.sizes().maxCoeff(), 12.0) << generated.description;
    EXPECT_EQ(BoxesPassedThroughTwoOpenings(generated.world, {pavilion}, SplitIntoLaps(generated.route)[0]), 1)
        << generated.description;
  }
}

// ---------------------------------------------------------------------------------------------
// Campus

bool InsideAny(const std::vector<Box>& boxes, const Vector2d& p) {
  return std::any_of(boxes.begin(), boxes.end(), [&p](const Box& box) { return box.contains(p); });
}

TEST(CampusWorld, RouteGoesInAndOutOfEveryBuildingByTwoDoors) {
  for (const WorldSpec& spec : SpecsOf(WorldKind::kCampus)) {
    const GeneratedWorld generated = MakeWorld(spec);
    EXPECT_GE(generated.buildings.size(), 2u) << generated.description;
    const auto lap = SplitIntoLaps(generated.route)[0];
    EXPECT_EQ(BoxesPassedThroughTwoOpenings(generated.world, generated.buildings, lap),
              static_cast<int>(generated.buildings.size()))
        << generated.description;
    const std::vector<Vector2d> samples = Sample(lap, 0.1);
    const auto outside = std::count_if(samples.begin(), samples.end(),
                                       [&](const Vector2d& p) { return !InsideAny(generated.buildings, p); });
    EXPECT_GT(outside, static_cast<long>(samples.size() / 4)) << generated.description;
  }
}

// Inside every building the route drives a corridor (walls within 1.2 m on both sides for at
// least half the way; doors along it make up much of the rest) and circles the building's centre
// (its bearings from the centre leave no gap of more than 90 degrees): a ring corridor round a
// core.
TEST(CampusWorld, BuildingsHaveRingCorridorsRoundACore) {
  for (const WorldSpec& spec : SpecsOf(WorldKind::kCampus)) {
    const GeneratedWorld generated = MakeWorld(spec);
    const auto lap = SplitIntoLaps(generated.route)[0];
    for (const Box& building : generated.buildings) {
      std::vector<double> bearings;
      int in_corridor = 0;
      for (std::size_t k = 0; k + 1 < lap.size(); ++k) {
        const Vector2d leg = lap[k + 1] - lap[k];
        const double heading = std::atan2(leg.y(), leg.x());
        for (const Vector2d& p : Sample({lap[k], lap[k + 1]}, 0.1)) {
          if (!building.contains(p)) continue;
          const Vector2d from_centre = p - building.center();
          bearings.push_back(std::atan2(from_centre.y(), from_centre.x()));
          const auto left = generated.world.CastRay(p, heading + M_PI / 2.0, 1.2);
          const auto right = generated.world.CastRay(p, heading - M_PI / 2.0, 1.2);
          if (left && right) ++in_corridor;
        }
      }
      ASSERT_FALSE(bearings.empty()) << generated.description;
      EXPECT_GE(in_corridor, 0.5 * bearings.size()) << generated.description;
      std::sort(bearings.begin(), bearings.end());
      double largest_gap = bearings.front() + 2.0 * M_PI - bearings.back();
      for (std::size_t k = 1; k < bearings.size(); ++k)
        largest_gap = std::max(largest_gap, bearings[k] - bearings[k - 1]);
      EXPECT_LT(largest_gap, M_PI / 2.0) << generated.description;
    }
  }
}

// Trees stand about the yard, and line the route where it crosses the yard: at least one trunk
// within 3 m of the route per 10 m of route outside the buildings.
TEST(CampusWorld, TreesLineTheYardRoute) {
  constexpr double kStepMeters = 0.5;
  for (const WorldSpec& spec : SpecsOf(WorldKind::kCampus)) {
    const GeneratedWorld generated = MakeWorld(spec);
    std::vector<Vector2d> yard_route;
    for (const Vector2d& p : Sample(SplitIntoLaps(generated.route)[0], kStepMeters))
      if (!InsideAny(generated.buildings, p)) yard_route.push_back(p);
    int in_yard = 0, lining_route = 0;
    for (const Pillar& tree : generated.world.pillars) {
      if (InsideAny(generated.buildings, tree.center)) continue;
      ++in_yard;
      double nearest = std::numeric_limits<double>::infinity();
      for (const Vector2d& p : yard_route) nearest = std::min(nearest, (p - tree.center).norm() - tree.radius_meters);
      if (nearest < 3.0) ++lining_route;
    }
    EXPECT_GE(in_yard, 30) << generated.description;
    EXPECT_GE(lining_route, yard_route.size() * kStepMeters / 10.0) << generated.description;
  }
}

}  // namespace
}  // namespace raslam::sim
