#include "raslam/grid/occupancy_grid.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "print_occupancy.hpp"
#include "raslam/sim/simulator.hpp"
#include "raslam/sim/world.hpp"
#include "test_support.hpp"

namespace raslam::grid {
namespace {

constexpr double kResolution = 0.05;

// A scan ray cast in `world` from the laser at `map_from_laser`: beam i at angle_min + i·step;
// beams that hit nothing within max_range read `no_return`.
LaserScan CastScan(const sim::World& world, const Pose2& map_from_laser, int beams, double angle_min, double step,
                   double max_range = 30.0, float no_return = 50.0f) {
  LaserScan scan;
  scan.angle_min_radians = angle_min;
  scan.angle_increment_radians = step;
  scan.no_return_range_meters = no_return;
  for (int i = 0; i < beams; ++i) {
    const auto range =
        world.CastRay(map_from_laser.translation(), map_from_laser.theta() + angle_min + i * step, max_range);
    scan.ranges_meters.push_back(range ? static_cast<float>(*range) : no_return);
  }
  return scan;
}

LaserScan FullCircleScan(const sim::World& world, const Pose2& map_from_laser) {
  return CastScan(world, map_from_laser, 360, -M_PI, M_PI / 180.0);
}

// A closed room of 12 m x 9 m around the origin.
sim::World Room() {
  sim::World world;
  world.walls = {
      {{-4.0, -4.0}, {8.0, -4.0}}, {{8.0, -4.0}, {8.0, 5.0}}, {{8.0, 5.0}, {-4.0, 5.0}}, {{-4.0, 5.0}, {-4.0, -4.0}}};
  return world;
}

// The endpoint of beam i as InsertScan computes it.
Eigen::Vector2d Endpoint(const LaserScan& scan, const Pose2& map_from_laser, int i) {
  const double angle = map_from_laser.theta() + scan.angle_min_radians + i * scan.angle_increment_radians;
  return map_from_laser.translation() + scan.ranges_meters[i] * Eigen::Vector2d(std::cos(angle), std::sin(angle));
}

// Runs `frames` frames of the demo simulator and inserts each scan at its true pose.
std::vector<Pose2> InsertDemoFrames(OccupancyGrid& grid, int frames) {
  sim::Simulator simulator(sim::MakeDemoWorld(), sim::MakeDemoPath());
  std::vector<Pose2> poses;
  Frame frame;
  for (int i = 0; i < frames && simulator.Next(frame); ++i) {
    const Pose2 map_from_robot = simulator.ground_truth().back().pose;
    grid.InsertScan(frame.scan, map_from_robot * frame.robot_from_laser);
    poses.push_back(map_from_robot);
  }
  return poses;
}

// The first `count` scans of the simulated demo run, each with its laser's true pose.
void DemoScans(int count, std::vector<LaserScan>* scans, std::vector<Pose2>* poses) {
  sim::Simulator simulator(sim::MakeDemoWorld(), sim::MakeDemoPath());
  Frame frame;
  for (int i = 0; i < count && simulator.Next(frame); ++i) {
    scans->push_back(frame.scan);
    poses->push_back(simulator.ground_truth().back().pose * frame.robot_from_laser);
  }
}

// Every cell of the window: the slice holds the leaf's log-odds, or 0 where the tree has no leaf.
::testing::AssertionResult SliceMatchesTree(const OccupancyGrid& grid, std::size_t* observed_cells) {
  const CellBox& box = grid.bounds();
  std::size_t observed = 0;
  for (int cy = box.min_cy; cy <= box.max_cy(); ++cy) {
    for (int cx = box.min_cx; cx <= box.max_cx(); ++cx) {
      const octomap::OcTreeNode* leaf = grid.tree().search(OccupancyGrid::KeyOf(cx, cy));
      const double expected = leaf != nullptr ? leaf->getLogOdds() : 0.0;
      if (grid.LogOdds(cx, cy) != expected || grid.Observed(cx, cy) != (leaf != nullptr)) {
        return ::testing::AssertionFailure()
               << "cell (" << cx << ", " << cy << "): slice " << grid.LogOdds(cx, cy) << ", tree "
               << (leaf != nullptr ? std::to_string(leaf->getLogOdds()) : "none");
      }
      observed += leaf != nullptr ? 1 : 0;
    }
  }
  *observed_cells = observed;
  return ::testing::AssertionSuccess();
}

std::vector<Eigen::Vector2i> OccupiedCells(const OccupancyGrid& grid) {
  std::vector<Eigen::Vector2i> cells;
  const CellBox& box = grid.bounds();
  for (int cy = box.min_cy; cy <= box.max_cy(); ++cy) {
    for (int cx = box.min_cx; cx <= box.max_cx(); ++cx) {
      if (grid.CellOccupancy(cx, cy) == Occupancy::kOccupied) cells.emplace_back(cx, cy);
    }
  }
  return cells;
}

// The field by brute force: distance from the query's cell centre to every occupied cell centre.
double BruteForceDistance(const OccupancyGrid& grid, const std::vector<Eigen::Vector2i>& occupied,
                          const Eigen::Vector2d& point) {
  const double truncation = grid.options().likelihood_max_distance_meters;
  const Eigen::Vector2i cell = grid.CellOf(point);
  if (!grid.bounds().Contains(cell.x(), cell.y())) return truncation;
  double best = truncation;
  for (const Eigen::Vector2i& o : occupied) {
    best = std::min(best, grid.resolution_meters() * (o - cell).cast<double>().norm());
  }
  return best;
}

// Compares the field with brute force at `points`; returns the number of mismatches.
int FieldMismatches(const OccupancyGrid& grid, const std::vector<Eigen::Vector2d>& points) {
  const std::vector<Eigen::Vector2i> occupied = OccupiedCells(grid);
  int mismatches = 0;
  for (const Eigen::Vector2d& p : points) {
    const double expected = BruteForceDistance(grid, occupied, p);
    const double actual = grid.DistanceToObstacleMeters(p);
    if (std::abs(expected - actual) > 1e-6) {
      if (mismatches < 5) {
        ADD_FAILURE() << "at (" << p.x() << ", " << p.y() << "): field " << actual << ", brute force " << expected;
      }
      ++mismatches;
    }
  }
  return mismatches;
}

// Random points over the known area plus a margin, and points right next to occupied cells.
std::vector<Eigen::Vector2d> QueryPoints(const OccupancyGrid& grid, int count, unsigned seed) {
  std::mt19937 rng(seed);
  const CellBox& known = grid.known_bounds();
  const double r = grid.resolution_meters();
  std::uniform_real_distribution<double> x(known.min_cx * r - 1.0, (known.max_cx() + 1) * r + 1.0);
  std::uniform_real_distribution<double> y(known.min_cy * r - 1.0, (known.max_cy() + 1) * r + 1.0);
  std::vector<Eigen::Vector2d> points;
  for (int i = 0; i < count; ++i) points.emplace_back(x(rng), y(rng));
  const std::vector<Eigen::Vector2i> occupied = OccupiedCells(grid);
  std::uniform_real_distribution<double> offset(-0.6, 0.6);
  for (int i = 0; i < count / 4 && !occupied.empty(); ++i) {
    const Eigen::Vector2i& cell = occupied[rng() % occupied.size()];
    points.push_back(grid.CellCenter(cell.x(), cell.y()) + Eigen::Vector2d(offset(rng), offset(rng)));
  }
  return points;
}

TEST(OccupancyGridOptions, EachInvalidFieldIsNamed) {
  struct Case {
    std::function<void(OccupancyGridOptions&)> mutate;
    const char* field;
  };
  const std::vector<Case> cases = {
      {[](auto& o) { o.resolution_meters = 0.0; }, "resolution_meters"},
      {[](auto& o) { o.resolution_meters = std::nan(""); }, "resolution_meters"},
      {[](auto& o) { o.hit_probability = 0.5; }, "hit_probability"},
      {[](auto& o) { o.miss_probability = 0.6; }, "miss_probability"},
      {[](auto& o) { o.clamp_min_probability = 0.0; }, "clamp_min_probability"},
      {[](auto& o) { o.clamp_max_probability = 1.0; }, "clamp_max_probability"},
      {[](auto& o) { o.occupied_probability = 0.98; }, "occupied_probability"},
      {[](auto& o) { o.occupied_probability = 0.5; }, "occupied_probability"},
      {[](auto& o) { o.free_probability = 0.1; }, "free_probability"},
      {[](auto& o) { o.free_probability = 0.5; }, "free_probability"},
      {[](auto& o) { o.max_range_meters = -1.0; }, "max_range_meters"},
      {[](auto& o) { o.max_range_meters = 1000.0; }, "max_range_meters"},
      {[](auto& o) { o.no_return_free_range_meters = -0.1; }, "no_return_free_range_meters"},
      {[](auto& o) { o.no_return_free_range_meters = 31.0; }, "no_return_free_range_meters"},
      {[](auto& o) { o.likelihood_max_distance_meters = 0.0; }, "likelihood_max_distance_meters"},
  };
  EXPECT_NO_THROW(OccupancyGrid(OccupancyGridOptions{}));
  for (const Case& c : cases) {
    OccupancyGridOptions options;
    c.mutate(options);
    try {
      OccupancyGrid grid(options);
      ADD_FAILURE() << c.field << ": no exception";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(c.field), std::string::npos) << e.what();
    }
  }
}

// A wall across the x axis at x = 5.025 (the middle of cell column 100) seen head-on from
// (0.51, 0.026): cells before it free, the endpoint cells occupied, nothing behind it known.
TEST(OccupancyGrid, RayCastingMarksFreeCellsBeforeAWallAndTheEndpointOccupied) {
  sim::World world;
  world.walls = {{{5.025, -10.0}, {5.025, 10.0}}};
  const Pose2 map_from_laser(0.51, 0.026, 0.0);
  const LaserScan scan = CastScan(world, map_from_laser, 61, -M_PI / 6.0, M_PI / 180.0);
  OccupancyGrid grid;
  grid.InsertScan(scan, map_from_laser);
  const float hit = grid.tree().getProbHitLog();
  const float miss = grid.tree().getProbMissLog();

  // The beam along the x axis (beam 30): cells 10 .. 99 of row 0 get a miss, 100 a hit.
  EXPECT_EQ(grid.CellOf(Endpoint(scan, map_from_laser, 30)), Eigen::Vector2i(100, 0));
  for (int cx = 10; cx < 100; ++cx) EXPECT_EQ(grid.LogOdds(cx, 0), miss) << "cx " << cx;
  EXPECT_EQ(grid.LogOdds(100, 0), hit);
  // One hit (0.7) makes a cell occupied; a miss (0.4) is not yet below free_probability (0.25):
  // three are (0.4³ odds).
  EXPECT_EQ(grid.CellOccupancy(100, 0), Occupancy::kOccupied);
  EXPECT_EQ(grid.CellOccupancy(50, 0), Occupancy::kUnknown);
  grid.InsertScan(scan, map_from_laser);
  EXPECT_EQ(grid.CellOccupancy(50, 0), Occupancy::kUnknown);
  grid.InsertScan(scan, map_from_laser);
  for (int cx = 10; cx < 100; ++cx) {
    EXPECT_EQ(grid.CellOccupancy(cx, 0), Occupancy::kFree) << "cx " << cx;
    EXPECT_EQ(grid.LogOdds(cx, 0), miss + miss + miss) << "cx " << cx;
  }
  EXPECT_EQ(grid.CellOccupancy(100, 0), Occupancy::kOccupied);
  for (int cx = 101; cx < 140; ++cx) {
    EXPECT_EQ(grid.CellOccupancy(cx, 0), Occupancy::kUnknown) << "cx " << cx;
    EXPECT_EQ(grid.tree().search(OccupancyGrid::KeyOf(cx, 0)), nullptr) << "cx " << cx;
  }

  // Every beam: its endpoint cell occupied, the points along it up to 8 cm short of it free.
  std::vector<Eigen::Vector2i> endpoints;
  for (int i = 0; i < 61; ++i) {
    const Eigen::Vector2d end = Endpoint(scan, map_from_laser, i);
    endpoints.push_back(grid.CellOf(end));
    EXPECT_EQ(grid.At(end), Occupancy::kOccupied) << "beam " << i;
    const double range = scan.ranges_meters[i];
    for (double t = 0.0; t < range - 0.08; t += 0.02) {
      const Eigen::Vector2d p = map_from_laser.translation() + t / range * (end - map_from_laser.translation());
      ASSERT_EQ(grid.At(p), Occupancy::kFree) << "beam " << i << " at " << t << " m";
    }
  }
  std::sort(endpoints.begin(), endpoints.end(),
            [](const auto& a, const auto& b) { return a.x() != b.x() ? a.x() < b.x() : a.y() < b.y(); });
  endpoints.erase(std::unique(endpoints.begin(), endpoints.end()), endpoints.end());
  EXPECT_EQ(grid.occupied_cells(), endpoints.size());
  EXPECT_EQ(OccupiedCells(grid).size(), endpoints.size());

  // Nothing behind the wall was touched anywhere.
  const CellBox& box = grid.bounds();
  for (int cy = box.min_cy; cy <= box.max_cy(); ++cy) {
    for (int cx = 101; cx <= box.max_cx(); ++cx) ASSERT_FALSE(grid.Observed(cx, cy));
  }
}

// Beam A ends in a cell that beam B, at almost the same angle, crosses: in either order the cell
// gets exactly one hit and no miss.
TEST(OccupancyGrid, AHitWinsOverAMissOfTheSameScan) {
  const Pose2 map_from_laser(0.51, 0.026, 0.0);
  for (const bool short_first : {true, false}) {
    LaserScan scan;
    scan.angle_min_radians = 0.0;
    scan.angle_increment_radians = 1e-4;
    scan.no_return_range_meters = 50.0;
    scan.ranges_meters = short_first ? std::vector<float>{2.0f, 4.0f} : std::vector<float>{4.0f, 2.0f};
    OccupancyGrid grid;
    grid.InsertScan(scan, map_from_laser);
    const Eigen::Vector2i end = grid.CellOf(Endpoint(scan, map_from_laser, short_first ? 0 : 1));
    EXPECT_FLOAT_EQ(grid.LogOdds(end.x(), end.y()), grid.tree().getProbHitLog());
    // The long beam does cross it: the cells on both sides got a miss.
    EXPECT_EQ(grid.LogOdds(end.x() - 1, end.y()), grid.tree().getProbMissLog());
    EXPECT_EQ(grid.LogOdds(end.x() + 1, end.y()), grid.tree().getProbMissLog());
  }
}

// Near the laser hundreds of beams cross the same cells; each still gets one update per scan.
TEST(OccupancyGrid, EachCellGetsAtMostOneUpdatePerScan) {
  OccupancyGrid grid;
  const Pose2 map_from_laser(0.3, -0.2, 0.4);
  grid.InsertScan(FullCircleScan(Room(), map_from_laser), map_from_laser);
  const float hit = grid.tree().getProbHitLog();
  const float miss = grid.tree().getProbMissLog();
  const CellBox& box = grid.bounds();
  std::size_t observed = 0;
  for (int cy = box.min_cy; cy <= box.max_cy(); ++cy) {
    for (int cx = box.min_cx; cx <= box.max_cx(); ++cx) {
      if (!grid.Observed(cx, cy)) continue;
      ++observed;
      const float value = static_cast<float>(grid.LogOdds(cx, cy));
      ASSERT_TRUE(value == hit || value == miss) << "cell (" << cx << ", " << cy << "): " << value;
    }
  }
  EXPECT_GT(observed, 10000u);
  const Eigen::Vector2i laser = grid.CellOf(map_from_laser.translation());
  EXPECT_FLOAT_EQ(grid.LogOdds(laser.x(), laser.y()), miss);
}

TEST(OccupancyGrid, NoReturnBeamsClearOnlyUpToTheSetRangeAndMarkNothingOccupied) {
  OccupancyGridOptions options;
  options.no_return_free_range_meters = 4.0;
  options.max_range_meters = 30.0;
  const Pose2 map_from_laser(1.02, -0.73, 0.3);
  LaserScan scan;
  scan.angle_min_radians = -M_PI;
  scan.angle_increment_radians = M_PI / 90.0;
  scan.no_return_range_meters = 50.0;
  const float kinds[] = {std::numeric_limits<float>::quiet_NaN(), 50.0f, 35.0f, std::numeric_limits<float>::infinity()};
  for (int i = 0; i < 180; ++i) scan.ranges_meters.push_back(kinds[i % 4]);

  OccupancyGrid grid(options);
  for (int i = 0; i < 3; ++i) grid.InsertScan(scan, map_from_laser);  // three misses read free
  EXPECT_EQ(grid.occupied_cells(), 0u);
  EXPECT_TRUE(OccupiedCells(grid).empty());

  double farthest = 0.0;
  const CellBox& box = grid.bounds();
  for (int cy = box.min_cy; cy <= box.max_cy(); ++cy) {
    for (int cx = box.min_cx; cx <= box.max_cx(); ++cx) {
      if (!grid.Observed(cx, cy)) continue;
      EXPECT_EQ(grid.CellOccupancy(cx, cy), Occupancy::kFree);
      farthest = std::max(farthest, (grid.CellCenter(cx, cy) - map_from_laser.translation()).norm());
    }
  }
  // Cleared to 4 m: no cell centre beyond 4 m + half a cell diagonal, and cells out to 3.9 m free.
  EXPECT_LE(farthest, 4.0 + kResolution * std::sqrt(0.5));
  EXPECT_GT(farthest, 3.9);
  for (int i = 0; i < 180; ++i) {
    const double angle = map_from_laser.theta() + scan.angle_min_radians + i * scan.angle_increment_radians;
    const Eigen::Vector2d direction(std::cos(angle), std::sin(angle));
    EXPECT_EQ(grid.At(map_from_laser.translation() + 3.9 * direction), Occupancy::kFree) << i;
    EXPECT_EQ(grid.At(map_from_laser.translation() + 4.1 * direction), Occupancy::kUnknown) << i;
    EXPECT_EQ(grid.At(map_from_laser.translation() + 35.0 * direction), Occupancy::kUnknown) << i;
  }

  options.no_return_free_range_meters = 0.0;
  OccupancyGrid nothing(options);
  nothing.InsertScan(scan, map_from_laser);
  EXPECT_TRUE(nothing.known_bounds().empty());
}

TEST(OccupancyGrid, ClampingHoldsAfterManyInserts) {
  OccupancyGrid grid;
  const Pose2 map_from_laser(0.3, -0.2, 0.4);
  const LaserScan scan = FullCircleScan(Room(), map_from_laser);
  for (int i = 0; i < 60; ++i) grid.InsertScan(scan, map_from_laser);
  const float low = grid.tree().getClampingThresMinLog();
  const float high = grid.tree().getClampingThresMaxLog();
  EXPECT_FLOAT_EQ(low, octomap::logodds(0.12));
  EXPECT_FLOAT_EQ(high, octomap::logodds(0.97));
  const CellBox& box = grid.bounds();
  for (int cy = box.min_cy; cy <= box.max_cy(); ++cy) {
    for (int cx = box.min_cx; cx <= box.max_cx(); ++cx) {
      ASSERT_GE(grid.LogOdds(cx, cy), low);
      ASSERT_LE(grid.LogOdds(cx, cy), high);
    }
  }
  const Eigen::Vector2i wall = grid.CellOf(Endpoint(scan, map_from_laser, 180));
  EXPECT_EQ(static_cast<float>(grid.LogOdds(wall.x(), wall.y())), high);
  const Eigen::Vector2i laser = grid.CellOf(map_from_laser.translation());
  EXPECT_EQ(static_cast<float>(grid.LogOdds(laser.x(), laser.y())), low);
}

// Each cell update is OctoMap's own: a cell hit and missed in a random order holds, after each
// scan, exactly the log-odds OcTree::updateNode gives the same sequence (clamping included), in
// the slice and in the tree built from it.
TEST(OccupancyGrid, CellUpdatesAreOctomapsUpdateNode) {
  OccupancyGrid grid;
  octomap::OcTree reference(kResolution);
  reference.setProbHit(0.7);
  reference.setProbMiss(0.4);
  reference.setClampingThresMin(0.12);
  reference.setClampingThresMax(0.97);
  const Pose2 map_from_laser(0.025, 0.025, 0.0);
  const Eigen::Vector2i cell = grid.CellOf({1.025, 0.025});  // the end of a 1 m beam along x
  const octomap::OcTreeKey key = OccupancyGrid::KeyOf(cell.x(), cell.y());
  std::mt19937 rng(17);
  for (int i = 0; i < 80; ++i) {
    // A run of hits or of misses (a 2 m beam crosses the cell), long enough to reach the clamps.
    const bool hit = (i / 7 + rng() % 2) % 2 == 0;
    LaserScan scan;
    scan.angle_min_radians = 0.0;
    scan.angle_increment_radians = 0.01;
    scan.ranges_meters = {hit ? 1.0f : 2.0f};
    grid.InsertScan(scan, map_from_laser);
    reference.updateNode(key, hit);
    const octomap::OcTreeNode* expected = reference.search(key);
    ASSERT_NE(expected, nullptr);
    ASSERT_EQ(static_cast<float>(grid.LogOdds(cell.x(), cell.y())), expected->getLogOdds()) << "scan " << i;
    if (i % 10 == 9) {
      const octomap::OcTreeNode* leaf = grid.tree().search(key);
      ASSERT_NE(leaf, nullptr);
      ASSERT_EQ(leaf->getLogOdds(), expected->getLogOdds()) << "scan " << i;
    }
  }
}

// The tree is built from the slice when asked for; after many scans it says what the slice
// says, and its inner nodes are what OcTree::updateInnerOccupancy would make them.
TEST(OccupancyGrid, SliceAndInnerNodesMatchTheTreeAfterManyInserts) {
  OccupancyGrid grid;
  InsertDemoFrames(grid, 200);
  std::size_t observed = 0;
  EXPECT_TRUE(SliceMatchesTree(grid, &observed));
  EXPECT_GT(observed, 50000u);
  EXPECT_EQ(grid.tree().getNumLeafNodes(), observed);
  EXPECT_EQ(grid.tree().size(), grid.tree().calcNumNodes());

  octomap::OcTree reference(grid.tree());
  reference.updateInnerOccupancy();
  std::size_t nodes = 0, mismatches = 0;
  for (auto it = grid.tree().begin_tree(), end = grid.tree().end_tree(); it != end; ++it) {
    // search() takes depth 0 to mean the leaves.
    const octomap::OcTreeNode* other =
        it.getDepth() == 0 ? reference.getRoot() : reference.search(it.getKey(), it.getDepth());
    ++nodes;
    if (other == nullptr || other->getLogOdds() != it->getLogOdds()) {
      ++mismatches;
      ADD_FAILURE() << "node at depth " << it.getDepth() << " key (" << it.getKey()[0] << ", " << it.getKey()[1] << ", "
                    << it.getKey()[2] << "): " << it->getLogOdds() << " vs updateInnerOccupancy "
                    << (other != nullptr ? std::to_string(other->getLogOdds()) : "none");
    }
  }
  EXPECT_EQ(mismatches, 0u) << "of " << nodes << " nodes";
  EXPECT_GT(nodes, observed);
}

TEST(OccupancyGrid, LikelihoodFieldEqualsBruteForce) {
  OccupancyGrid grid;
  InsertDemoFrames(grid, 60);
  ASSERT_GT(grid.occupied_cells(), 1000u);
  EXPECT_EQ(FieldMismatches(grid, QueryPoints(grid, 3000, 7)), 0);
  // Outside the window, and for a NaN point, the truncation distance.
  EXPECT_EQ(grid.DistanceToObstacleMeters({900.0, -900.0}), 0.5f);
  EXPECT_EQ(grid.DistanceToObstacleMeters({std::nan(""), 1.0}), 0.5f);
}

// A panel stands in the room for a few scans and is then gone: its cells stop being occupied and
// the field around them must follow.
TEST(OccupancyGrid, LikelihoodFieldFollowsCellsThatBecomeFreeAgain) {
  sim::World with_panel = Room();
  with_panel.walls.push_back({{3.025, -1.0}, {3.025, 1.0}});
  const sim::World without_panel = Room();
  OccupancyGrid grid;
  const Pose2 at(0.1, 0.05, 0.0);
  for (int i = 0; i < 3; ++i) grid.InsertScan(FullCircleScan(with_panel, at), at);
  const Eigen::Vector2i panel = grid.CellOf({3.025, 0.06});
  ASSERT_EQ(grid.CellOccupancy(panel.x(), panel.y()), Occupancy::kOccupied);
  const std::vector<Eigen::Vector2i> before = OccupiedCells(grid);
  EXPECT_EQ(FieldMismatches(grid, QueryPoints(grid, 1000, 11)), 0);

  std::mt19937 rng(3);
  std::uniform_real_distribution<double> jitter(-0.3, 0.3);
  for (int i = 0; i < 25; ++i) {
    const Pose2 pose(0.1 + jitter(rng), 0.05 + jitter(rng), jitter(rng));
    grid.InsertScan(FullCircleScan(without_panel, pose), pose);
  }
  int freed = 0;
  for (const Eigen::Vector2i& cell : before) {
    freed += grid.CellOccupancy(cell.x(), cell.y()) != Occupancy::kOccupied ? 1 : 0;
  }
  EXPECT_GE(freed, 30);
  EXPECT_NE(grid.CellOccupancy(panel.x(), panel.y()), Occupancy::kOccupied);
  EXPECT_NEAR(grid.DistanceToObstacleMeters({3.025, 0.06}), 0.5, 1e-6);

  std::vector<Eigen::Vector2d> points = QueryPoints(grid, 2000, 13);
  std::uniform_real_distribution<double> near_x(2.3, 3.7), near_y(-1.7, 1.7);
  for (int i = 0; i < 1000; ++i) points.emplace_back(near_x(rng), near_y(rng));
  EXPECT_EQ(FieldMismatches(grid, points), 0);
}

// InsertScans leaves the same cells as InsertScan one by one, and a field equal to brute force
// (it is computed once at the end); Clear makes every cell unknown again.
TEST(OccupancyGrid, InsertScansMatchesInsertingOneByOneAndClearForgetsAll) {
  std::vector<LaserScan> scans;
  std::vector<Pose2> poses;
  DemoScans(80, &scans, &poses);
  OccupancyGrid one_by_one, batch;
  for (std::size_t i = 0; i < scans.size(); ++i) one_by_one.InsertScan(scans[i], poses[i]);
  batch.InsertScan(scans[0], poses[0]);
  batch.Clear();
  EXPECT_EQ(batch.occupied_cells(), 0u);
  EXPECT_EQ(batch.scans_inserted(), 0u);
  EXPECT_EQ(batch.CellOccupancy(batch.CellOf(poses[0].translation()).x(), batch.CellOf(poses[0].translation()).y()),
            Occupancy::kUnknown);
  std::vector<OccupancyGrid::PlacedScan> placed;
  for (std::size_t i = 0; i < scans.size(); ++i) placed.push_back({&scans[i], poses[i]});
  batch.InsertScans(placed);
  EXPECT_EQ(batch.occupied_cells(), one_by_one.occupied_cells());
  EXPECT_EQ(batch.scans_inserted(), one_by_one.scans_inserted());
  const std::vector<Eigen::Vector2d> points = QueryPoints(one_by_one, 3000, 23);
  int differ = 0;
  for (const Eigen::Vector2d& p : points) {
    const Eigen::Vector2i c = one_by_one.CellOf(p);
    differ += one_by_one.LogOdds(c.x(), c.y()) != batch.LogOdds(c.x(), c.y()) ? 1 : 0;
    differ += one_by_one.DistanceToObstacleMeters(p) != batch.DistanceToObstacleMeters(p) ? 1 : 0;
  }
  EXPECT_EQ(differ, 0);
  EXPECT_EQ(FieldMismatches(batch, points), 0);
}

// A deferred field is computed once when the deferral ends, equal to brute force; the journal
// keeps each scan as InsertScan took it; Swap exchanges everything, the tree included.
TEST(OccupancyGrid, DeferredFieldJournalAndSwap) {
  std::vector<LaserScan> scans;
  std::vector<Pose2> poses;
  DemoScans(40, &scans, &poses);
  OccupancyGrid reference, deferred;
  for (std::size_t i = 0; i < scans.size(); ++i) reference.InsertScan(scans[i], poses[i]);
  deferred.DeferDistanceField(true);
  deferred.StartJournal();
  for (std::size_t i = 0; i < scans.size(); ++i) deferred.InsertScan(scans[i], poses[i]);
  const std::vector<Eigen::Vector2d> points = QueryPoints(reference, 3000, 29);
  EXPECT_EQ(deferred.DistanceToObstacleMeters(points.front()), 0.5f) << "the field waits for the deferral to end";
  deferred.DeferDistanceField(false);
  EXPECT_EQ(FieldMismatches(deferred, points), 0);
  const std::vector<OccupancyGrid::JournalEntry> journal = deferred.TakeJournal();
  ASSERT_EQ(journal.size(), scans.size());
  EXPECT_EQ(journal[7].scan.ranges_meters, scans[7].ranges_meters);
  EXPECT_EQ(journal[7].map_from_laser.x(), poses[7].x());
  EXPECT_TRUE(deferred.TakeJournal().empty());
  deferred.StopJournal();
  deferred.InsertScan(scans[0], poses[0]);
  EXPECT_TRUE(deferred.TakeJournal().empty());

  OccupancyGrid other;
  other.Swap(reference);
  EXPECT_EQ(reference.scans_inserted(), 0u);
  EXPECT_EQ(other.scans_inserted(), scans.size());
  EXPECT_EQ(FieldMismatches(other, points), 0);
  std::size_t observed = 0;
  EXPECT_TRUE(SliceMatchesTree(other, &observed));
  EXPECT_GT(observed, 1000u);
  OccupancyGridOptions coarser;
  coarser.resolution_meters = 0.1;
  OccupancyGrid coarse(coarser);
  EXPECT_THROW(coarse.Swap(other), std::invalid_argument);
}

TEST(OccupancyGrid, GrowingTheWindowKeepsCellsFieldAndTree) {
  OccupancyGrid grid;
  const sim::World room = Room();
  const Pose2 first(0.1, 0.05, 0.0);
  grid.InsertScan(FullCircleScan(room, first), first);
  const CellBox first_box = grid.known_bounds();
  std::vector<float> first_values;
  for (int cy = first_box.min_cy; cy <= first_box.max_cy(); ++cy) {
    for (int cx = first_box.min_cx; cx <= first_box.max_cx(); ++cx) {
      first_values.push_back(static_cast<float>(grid.LogOdds(cx, cy)));
    }
  }
  const std::vector<Eigen::Vector2d> points = QueryPoints(grid, 500, 17);
  std::vector<double> distances;
  for (const auto& p : points) distances.push_back(grid.DistanceToObstacleMeters(p));

  sim::World far_room = room;  // the same room, moved far off in two directions
  for (auto& wall : far_room.walls) {
    wall.from += Eigen::Vector2d(45.0, -30.0);
    wall.to += Eigen::Vector2d(45.0, -30.0);
  }
  const Pose2 second(45.1, -29.95, 1.0);
  grid.InsertScan(FullCircleScan(far_room, second), second);
  for (auto& wall : far_room.walls) {
    wall.from += Eigen::Vector2d(-90.0, 60.0);
    wall.to += Eigen::Vector2d(-90.0, 60.0);
  }
  const Pose2 third(-44.9, 30.05, 2.0);
  grid.InsertScan(FullCircleScan(far_room, third), third);
  ASSERT_GT(grid.bounds().width, 1500);

  std::size_t k = 0;
  for (int cy = first_box.min_cy; cy <= first_box.max_cy(); ++cy) {
    for (int cx = first_box.min_cx; cx <= first_box.max_cx(); ++cx) {
      ASSERT_EQ(static_cast<float>(grid.LogOdds(cx, cy)), first_values[k++]);
    }
  }
  for (std::size_t i = 0; i < points.size(); ++i) {
    ASSERT_EQ(grid.DistanceToObstacleMeters(points[i]), distances[i]);
  }
  std::size_t observed = 0;
  EXPECT_TRUE(SliceMatchesTree(grid, &observed));
  std::vector<Eigen::Vector2d> far_points;
  for (int i = 0; i < 300; ++i) {
    far_points.push_back(second.translation() + Eigen::Vector2d(0.013 * i - 3.0, 0.011 * i - 2.0));
  }
  EXPECT_EQ(FieldMismatches(grid, far_points), 0);
}

TEST(OccupancyGrid, ScanLogLikelihoodSumsTheEndpointModel) {
  OccupancyGrid grid;
  const sim::World room = Room();
  const Pose2 at(0.1, 0.05, 0.0);
  for (int i = 0; i < 3; ++i) grid.InsertScan(FullCircleScan(room, at), at);

  const Pose2 robot(1.3, 0.8, 0.2);
  const LaserScan scan = FullCircleScan(room, robot);
  OccupancyGrid::Points points;
  for (int i = 0; i < 360; i += 3) {
    const double angle = scan.angle_min_radians + i * scan.angle_increment_radians;
    points.emplace_back(scan.ranges_meters[i] * std::cos(angle), scan.ranges_meters[i] * std::sin(angle));
  }
  points.emplace_back(30.0f, 30.0f);  // far outside the window: the truncation
  const double sigma = 0.1, huber = 0.05;
  double expected = 0.0, expected_huber = 0.0;
  int truncated = 0, beyond_huber = 0;
  for (const Eigen::Vector2f& p : points) {
    const Eigen::Vector2d point_map = robot * p.cast<double>();
    const double d = grid.EndpointDistanceMeters(point_map);
    if (d == 0.5) ++truncated;
    expected -= d * d / (2.0 * sigma * sigma);
    if (d > huber) ++beyond_huber;
    expected_huber -= (d <= huber ? 0.5 * d * d : huber * (d - 0.5 * huber)) / (sigma * sigma);
  }
  EXPECT_GE(truncated, 1);
  EXPECT_GE(beyond_huber, 1);
  EXPECT_NEAR(grid.ScanLogLikelihood(points, robot, sigma), expected, 1e-9 * std::abs(expected));
  EXPECT_NEAR(grid.ScanLogLikelihood(points, robot, sigma, huber), expected_huber, 1e-9 * std::abs(expected_huber));
  const Pose2 shifted(1.45, 0.7, 0.25);
  EXPECT_GT(grid.ScanLogLikelihood(points, robot, sigma), grid.ScanLogLikelihood(points, shifted, sigma) + 10.0);
  EXPECT_THROW(grid.ScanLogLikelihood(points, robot, 0.0), std::invalid_argument);
  EXPECT_THROW(grid.ScanLogLikelihood(points, robot, sigma, 0.0), std::invalid_argument);
}

// The endpoint distance interpolates the field bilinearly between cell centres: equal to it at
// a centre, continuous across cells, and its gradient is the derivative of that interpolation.
TEST(OccupancyGrid, EndpointDistanceInterpolatesTheFieldWithItsGradient) {
  OccupancyGrid grid;
  const sim::World room = Room();
  const Pose2 at(0.1, 0.05, 0.0);
  for (int i = 0; i < 3; ++i) grid.InsertScan(FullCircleScan(room, at), at);
  int compared = 0;
  for (int cx = 146; cx <= 170; cx += 2) {  // across the wall at x = 8 m
    for (int cy = -30; cy <= 30; cy += 5) {
      const Eigen::Vector2d centre = grid.CellCenter(cx, cy);
      const double field = grid.DistanceToObstacleMeters(centre);
      if (field >= 0.5) continue;
      EXPECT_NEAR(grid.EndpointDistanceMeters(centre), field, 1e-6);
      // Inside the square between four centres the interpolation is smooth: compare the
      // gradient with central differences there.
      const Eigen::Vector2d inside = centre + Eigen::Vector2d(0.013, 0.021);
      Eigen::Vector2d gradient;
      grid.EndpointDistanceMeters(inside, &gradient);
      const double h = 1e-5;
      const double gx = (grid.EndpointDistanceMeters(inside + Eigen::Vector2d(h, 0)) -
                         grid.EndpointDistanceMeters(inside - Eigen::Vector2d(h, 0))) /
                        (2 * h);
      const double gy = (grid.EndpointDistanceMeters(inside + Eigen::Vector2d(0, h)) -
                         grid.EndpointDistanceMeters(inside - Eigen::Vector2d(0, h))) /
                        (2 * h);
      EXPECT_NEAR(gradient.x(), gx, 1e-4);
      EXPECT_NEAR(gradient.y(), gy, 1e-4);
      ++compared;
    }
  }
  EXPECT_GT(compared, 50);
  Eigen::Vector2d gradient(1.0, 1.0);
  EXPECT_EQ(grid.EndpointDistanceMeters({900.0, -900.0}, &gradient), 0.5f);
  EXPECT_EQ(gradient, Eigen::Vector2d::Zero());
  EXPECT_EQ(grid.EndpointDistanceMeters({std::nan(""), 1.0}), 0.5f);
}

// Space seen free many times, away from walls, is "seen free"; a wall, the cells next to it
// within the margin, unseen space and space seen free only once are not.
TEST(OccupancyGrid, IsSeenFreeNeedsManyMissesAndAMarginFromWalls) {
  OccupancyGrid grid;
  const sim::World room = Room();
  const Pose2 at(0.1, 0.05, 0.0);
  grid.InsertScan(FullCircleScan(room, at), at);
  const double threshold = std::log(0.2 / 0.8);
  EXPECT_FALSE(grid.IsSeenFree({2.0, 1.0}, threshold, 2));  // one miss: 0.4
  // Scans from along a line, so that the rays cover every cell near the wall at x = 8 m.
  for (int i = 0; i < 40; ++i) {
    const Pose2 along(0.1, -0.5 + 0.025 * i, 0.0);
    grid.InsertScan(FullCircleScan(room, along), along);
  }
  EXPECT_TRUE(grid.IsSeenFree({2.0, 1.0}, threshold, 2));
  EXPECT_FALSE(grid.IsSeenFree({8.0, 1.0}, threshold, 2));   // on the wall
  EXPECT_FALSE(grid.IsSeenFree({7.93, 1.0}, threshold, 2));  // one cell in front of it
  EXPECT_TRUE(grid.IsSeenFree({7.8, 1.0}, threshold, 2));    // three cells in front
  EXPECT_FALSE(grid.IsSeenFree({20.0, 1.0}, threshold, 2));  // never seen
  EXPECT_FALSE(grid.IsSeenFree({std::nan(""), 1.0}, threshold, 2));
}

TEST(OccupancyGrid, RejectsPosesItCannotMap) {
  OccupancyGrid grid;
  const LaserScan scan = FullCircleScan(Room(), Pose2());
  EXPECT_THROW(grid.InsertScan(scan, Pose2(1620.0, 0.0, 0.0)), std::out_of_range);
  EXPECT_THROW(grid.InsertScan(scan, Pose2(0.0, std::nan(""), 0.0)), std::invalid_argument);
  EXPECT_NO_THROW(grid.InsertScan(scan, Pose2(1500.0, -1500.0, 0.0)));
  EXPECT_EQ(grid.scans_inserted(), 1u);
}

}  // namespace
}  // namespace raslam::grid
