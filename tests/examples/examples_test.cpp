// Runs the PCD examples (examples/04_pcd_trees.cpp, 05_carmen_to_pcd.cpp, 06_pcd_slam.cpp) as a
// user would and checks their outputs against the library run on the same input; runs example
// 07 (a program's own stage and likelihood term) and checks what it says each one changes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "raslam/core/frame.hpp"
#include "raslam/eval/relation_metric.hpp"
#include "raslam/features/tree_extractor.hpp"
#include "raslam/io/carmen_reader.hpp"
#include "raslam/io/pcd_directory_reader.hpp"
#include "raslam/io/pcd_scan.hpp"
#include "raslam/io/trajectory_io.hpp"
#include "raslam/pipeline/runner.hpp"
#include "raslam/sim/simulator.hpp"
#include "raslam/sim/world.hpp"
#include "test_support.hpp"

namespace raslam {
namespace {

namespace fs = std::filesystem;

using Outcome = testing::ProgramOutcome;

// Runs bin/raslam_example_<name> with `arguments` (already quoted as needed).
Outcome RunExample(const std::string& name, const std::string& arguments) {
  return testing::RunProgram("raslam_example_" + name, arguments);
}

std::string Quote(const std::string& text) { return "'" + text + "'"; }

double PathLength(const Trajectory& trajectory) {
  double length = 0.0;
  for (std::size_t i = 1; i < trajectory.size(); ++i)
    length += (trajectory[i].pose.translation() - trajectory[i - 1].pose.translation()).norm();
  return length;
}

// The pipeline (mode raslam) on the first `count` frames of a CARMEN log, as `raslam run` would.
Trajectory RunCarmen(const std::string& log, std::size_t count) {
  io::CarmenReader reader(log);
  FirstFrames first(reader, count);
  return pipeline::Run(first, pipeline::RunOptions()).laser_trajectory;
}

std::vector<std::string> PcdNames(const std::string& dir) {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.path().extension() == ".pcd") names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

// carmen_to_pcd then pcd_slam on a log; checks what both can check without the library run.
struct PcdRun {
  std::string pcd_dir;
  Trajectory trajectory;
  std::string summary;
};

PcdRun ConvertAndMap(const std::string& log, const std::string& convert_flags) {
  PcdRun run;
  const std::string dir = testing::MakeTempDir();
  run.pcd_dir = dir + "/scans";
  const Outcome convert = RunExample("05_carmen_to_pcd", Quote(log) + " " + Quote(run.pcd_dir) + " " + convert_flags);
  EXPECT_EQ(convert.status, 0) << convert.err;
  const Outcome slam = RunExample("06_pcd_slam", Quote(run.pcd_dir) + " " + Quote(dir + "/out"));
  EXPECT_EQ(slam.status, 0) << slam.err;
  run.summary = slam.out;
  if (slam.status == 0) run.trajectory = io::ReadTum(dir + "/out/trajectory.tum");
  return run;
}

TEST(Examples, CarmenToPcdWritesTheReadersFormat) {
  const std::string log = testing::FixtureDir() + "/carmen/aces_head.clf";
  const std::string dir = testing::MakeTempDir() + "/scans";
  const Outcome o = RunExample("05_carmen_to_pcd", Quote(log) + " " + Quote(dir));
  ASSERT_EQ(o.status, 0) << o.err;

  // One file per FLASER line, named by its ipc_timestamp text, and the odometry at each.
  io::CarmenReader carmen(log);
  std::vector<Frame> expected;
  for (Frame frame; carmen.Next(frame);) expected.push_back(frame);
  ASSERT_EQ(expected.size(), 8u);
  std::vector<std::string> names;
  for (const Frame& frame : expected) names.push_back(frame.timestamp + ".pcd");
  std::sort(names.begin(), names.end());
  EXPECT_EQ(PcdNames(dir), names);
  EXPECT_FALSE(fs::exists(dir + "/times.txt"));
  const Trajectory odometry = io::ReadTum(dir + "/odometry.tum");
  ASSERT_EQ(odometry.size(), expected.size());

  // Read back: the same stamps, odometry and beams (the returns; no-returns stay no-returns).
  io::PcdDirectoryReader reader(dir);
  std::size_t i = 0;
  for (Frame frame; reader.Next(frame); ++i) {
    ASSERT_LT(i, expected.size());
    const Frame& original = expected[i];
    EXPECT_EQ(frame.timestamp, original.timestamp);
    ASSERT_TRUE(frame.odom_from_robot.has_value());
    EXPECT_TRUE(
        testing::PosesNear(*original.odom_from_robot * original.robot_from_laser, *frame.odom_from_robot, 1e-6, 1e-6));
    // The scan is rebuilt from its first to its last return.
    const LaserScan& a = original.scan;
    const LaserScan& b = frame.scan;
    std::size_t first = 0;
    while (a.ranges_meters[first] >= a.no_return_range_meters) ++first;
    EXPECT_NEAR(b.angle_min_radians, a.angle_min_radians + first * a.angle_increment_radians, 1e-6);
    EXPECT_NEAR(b.angle_increment_radians, a.angle_increment_radians, 1e-7);
    ASSERT_LE(first + b.ranges_meters.size(), a.ranges_meters.size()) << "scan " << i;
    for (std::size_t k = 0; k < b.ranges_meters.size(); ++k) {
      const float original_range = a.ranges_meters[first + k];
      if (original_range >= a.no_return_range_meters) {
        EXPECT_GE(b.ranges_meters[k], b.no_return_range_meters) << "scan " << i << " beam " << k;
      } else {
        EXPECT_NEAR(b.ranges_meters[k], original_range, 1e-5) << "scan " << i << " beam " << k;
      }
    }
  }
  EXPECT_EQ(i, expected.size());

  // A second conversion into the same directory would mix two logs: refused.
  const Outcome again = RunExample("05_carmen_to_pcd", Quote(log) + " " + Quote(dir));
  EXPECT_EQ(again.status, 1);
  EXPECT_NE(again.err.find("already holds"), std::string::npos) << again.err;
}

TEST(Examples, PcdSlamOnConvertedAcesHeadFollowsTheCarmenRun) {
  const std::string log = testing::FixtureDir() + "/carmen/aces_head.clf";
  const PcdRun run = ConvertAndMap(log, "");
  const Trajectory carmen = RunCarmen(log, std::numeric_limits<std::size_t>::max());
  ASSERT_EQ(run.trajectory.size(), 8u);
  ASSERT_EQ(carmen.size(), 8u);
  for (std::size_t i = 0; i < carmen.size(); ++i) {
    EXPECT_EQ(run.trajectory[i].timestamp, carmen[i].timestamp);
    EXPECT_TRUE(testing::PosesNear(carmen[i].pose, run.trajectory[i].pose, 0.01, 0.005)) << "pose " << i;
  }
  EXPECT_NE(run.summary.find("mode raslam: 8 scans (8 with odometry"), std::string::npos) << run.summary;
}

TEST(Examples, PcdSlamTakesModeAndNoOdometryFlags) {
  const std::string log = testing::FixtureDir() + "/carmen/aces_head.clf";
  const std::string dir = testing::MakeTempDir();
  ASSERT_EQ(RunExample("05_carmen_to_pcd", Quote(log) + " " + Quote(dir + "/scans")).status, 0);
  const Outcome icp =
      RunExample("06_pcd_slam", Quote(dir + "/scans") + " " + Quote(dir + "/icp") + " --mode icp --no-odometry");
  ASSERT_EQ(icp.status, 0) << icp.err;
  EXPECT_NE(icp.out.find("mode icp: 8 scans (0 with odometry"), std::string::npos) << icp.out;
  EXPECT_EQ(io::ReadTum(dir + "/icp/trajectory.tum").size(), 8u);
  const Outcome bad = RunExample("06_pcd_slam", Quote(dir + "/scans") + " " + Quote(dir + "/bad") + " --mode teleport");
  EXPECT_EQ(bad.status, 1);
  EXPECT_NE(bad.err.find("unknown mode 'teleport'"), std::string::npos) << bad.err;
  const Outcome missing = RunExample("06_pcd_slam", Quote(dir + "/none") + " " + Quote(dir + "/out"));
  EXPECT_EQ(missing.status, 1);
  EXPECT_NE(missing.err.find(dir + "/none: no such directory"), std::string::npos) << missing.err;
}

// The real log: ACES's first 1000 scans (37 m of corridor), once as CARMEN and once through the
// PCD directory. The two inputs differ only by float rounding of the points, the beams
// before the first and after the last return of each scan, and odometry rounded to the TUM
// file's 6 decimals. docs/formats.md gives the figures (path 37.08 m against 37.03 m, poses at
// most 5.2 cm apart, relation error 0.0336 m against 0.0333 m); they hold here to 10 %. Under
// RASLAM_TEST_SCAN_LIMIT (the sanitizer run) the first that many scans, figures not checked.
TEST(Examples, PcdSlamOnFirst1000AcesScansMatchesTheCarmenRun) {
  std::string log, relations_path;
  RASLAM_REQUIRE_DATA("aces/aces.clf.gz", log);
  RASLAM_REQUIRE_DATA("aces/aces.relations", relations_path);
  const char* limit = std::getenv("RASLAM_TEST_SCAN_LIMIT");
  const std::size_t scans = limit != nullptr && *limit != '\0' ? std::stoul(limit) : 1000;
  const PcdRun run = ConvertAndMap(log, "--max-scans " + std::to_string(scans));
  const Trajectory carmen = RunCarmen(log, scans);
  ASSERT_EQ(run.trajectory.size(), scans);
  ASSERT_EQ(carmen.size(), scans);
  double max_difference = 0.0;
  for (std::size_t i = 0; i < scans; ++i) {
    ASSERT_EQ(run.trajectory[i].timestamp, carmen[i].timestamp) << "pose " << i;
    max_difference =
        std::max(max_difference, (run.trajectory[i].pose.translation() - carmen[i].pose.translation()).norm());
  }
  const double pcd_length = PathLength(run.trajectory);
  const double carmen_length = PathLength(carmen);
  const auto relations = io::ReadRelations(relations_path);
  const eval::RelationErrors pcd_errors = eval::EvaluateRelations(relations, run.trajectory);
  const eval::RelationErrors carmen_errors = eval::EvaluateRelations(relations, carmen);
  std::printf("path: PCD %.4f m, CARMEN %.4f m; largest pose difference %.4f m\n", pcd_length, carmen_length,
              max_difference);
  std::printf("relations (%zu used): PCD %.4f m, CARMEN %.4f m\n", pcd_errors.relations_used,
              pcd_errors.translation_meters.mean, carmen_errors.translation_meters.mean);
  EXPECT_EQ(pcd_errors.relations_used, carmen_errors.relations_used);
  if (scans != 1000) return;
  const auto near = [](double measured, double published) { return std::abs(measured - published) <= 0.1 * published; };
  EXPECT_PRED2(near, carmen_length, 37.03);
  EXPECT_PRED2(near, pcd_length, 37.08);
  EXPECT_LE(max_difference, 1.1 * 0.052);
  EXPECT_EQ(pcd_errors.relations_used, 141u);
  EXPECT_PRED2(near, pcd_errors.translation_meters.mean, 0.0336);
  EXPECT_PRED2(near, carmen_errors.translation_meters.mean, 0.0333);
}

struct CsvTree {
  double x = 0.0, y = 0.0, radius = 0.0;
};

std::vector<CsvTree> ReadTreesCsv(const std::string& text) {
  std::vector<CsvTree> trees;
  std::istringstream lines(text);
  std::string line;
  std::getline(lines, line);
  EXPECT_EQ(line, "x,y,radius,range,bearing,sigma_x,sigma_y");
  while (std::getline(lines, line)) {
    CsvTree tree;
    char comma1 = 0, comma2 = 0;
    std::istringstream fields(line);
    fields >> tree.x >> comma1 >> tree.y >> comma2 >> tree.radius;
    EXPECT_TRUE(fields && comma1 == ',' && comma2 == ',') << line;
    trees.push_back(tree);
  }
  return trees;
}

TEST(Examples, PcdTreesFindsTheTrunksOfTheFixture) {
  // tests/data/features/trunks_180.pcd: three trunks among walls (trunks.txt), one point per beam.
  const std::string scan = testing::FixtureDir() + "/features/trunks_180.pcd";
  const Outcome o = RunExample("04_pcd_trees", Quote(scan));
  ASSERT_EQ(o.status, 0) << o.err;
  const std::vector<CsvTree> trees = ReadTreesCsv(o.out);
  const std::vector<CsvTree> truth = {{4.829629, 1.294095, 0.2}, {2.598076, -1.5, 0.12}, {7.969558, -0.697246, 0.35}};
  ASSERT_EQ(trees.size(), truth.size()) << o.out;
  for (const CsvTree& t : truth) {
    const auto nearest = std::min_element(trees.begin(), trees.end(), [&](const CsvTree& a, const CsvTree& b) {
      return std::hypot(a.x - t.x, a.y - t.y) < std::hypot(b.x - t.x, b.y - t.y);
    });
    EXPECT_LT(std::hypot(nearest->x - t.x, nearest->y - t.y), 0.02) << "trunk at " << t.x << ", " << t.y;
    EXPECT_NEAR(nearest->radius, t.radius, 0.02);
  }
}

TEST(Examples, PcdTreesFindsTheTrunksOfASimulatedParkScan) {
  // The first scan of the simulated park (modules/sim), with a laser of 361 beams of 0.5°
  // (1 cm noise, 2 % dropouts). Its returns, in beam order, become the PCD; a no-return or a
  // dropout is no point.
  sim::SimulatorOptions options;
  options.laser.beam_count = 361;
  options.laser.angle_increment_radians = M_PI / 360.0;
  sim::Simulator simulator(sim::MakeParkWorld(), sim::MakeParkPath(), options);
  Frame frame;
  ASSERT_TRUE(simulator.Next(frame));
  const Pose2 map_from_laser = simulator.ground_truth().back().pose * frame.robot_from_laser;
  io::Points2f points;
  for (std::size_t i = 0; i < frame.scan.ranges_meters.size(); ++i) {
    const double range = frame.scan.ranges_meters[i];
    if (!(range > 0.0 && range < frame.scan.no_return_range_meters)) continue;
    const double angle = frame.scan.angle_min_radians + i * frame.scan.angle_increment_radians;
    points.emplace_back(static_cast<float>(range * std::cos(angle)), static_cast<float>(range * std::sin(angle)));
  }
  const std::string dir = testing::MakeTempDir();
  io::WritePcdScan(dir + "/scan.pcd", points);

  const Outcome o = RunExample(
      "04_pcd_trees", Quote(dir + "/scan.pcd") + " " + Quote(dir + "/trees.csv") + " " + Quote(dir + "/centres.pcd"));
  ASSERT_EQ(o.status, 0) << o.err;
  const std::vector<CsvTree> trees = ReadTreesCsv(testing::ReadText(dir + "/trees.csv"));

  // The trunks the laser sees well: in front, 5 beams wide or more (the extractor wants 4
  // points), and the ray to the centre hits the trunk first (not another trunk or a wall).
  const sim::World& world = simulator.world();
  std::vector<Eigen::Vector2d> visible_in_laser;
  for (const sim::Pillar& pillar : world.pillars) {
    const Eigen::Vector2d in_laser = map_from_laser.inverse() * pillar.center;
    const double range = in_laser.norm(), bearing = std::atan2(in_laser.y(), in_laser.x());
    const double width = 2.0 * std::asin(std::min(1.0, pillar.radius_meters / range));
    if (width < 5.0 * frame.scan.angle_increment_radians || std::abs(bearing) > 85.0 * M_PI / 180.0) continue;
    const auto hit = world.CastRay(map_from_laser.translation(), map_from_laser.theta() + bearing, 30.0);
    if (hit && std::abs(*hit - (range - pillar.radius_meters)) < 0.01) visible_in_laser.push_back(in_laser);
  }
  const std::size_t visible = visible_in_laser.size();
  // Every reported trunk is a trunk of the world, at its place and of its size.
  for (const CsvTree& tree : trees) {
    const Eigen::Vector2d center = map_from_laser * Eigen::Vector2d(tree.x, tree.y);
    double best = std::numeric_limits<double>::infinity(), radius = 0.0;
    for (const sim::Pillar& pillar : world.pillars) {
      if ((pillar.center - center).norm() < best) {
        best = (pillar.center - center).norm();
        radius = pillar.radius_meters;
      }
    }
    EXPECT_LT(best, 0.1) << "trunk at " << tree.x << ", " << tree.y << " (laser frame)";
    EXPECT_NEAR(tree.radius, radius, 0.05) << "trunk at " << tree.x << ", " << tree.y;
  }
  std::printf("%zu trunks reported, %zu visible 5 beams wide or more\n", trees.size(), visible);
  EXPECT_GE(visible, 5u);  // the scan is a test of trunks at all
  // Every trunk seen well is reported.
  for (const Eigen::Vector2d& center : visible_in_laser) {
    const bool found = std::any_of(trees.begin(), trees.end(), [&](const CsvTree& tree) {
      return (Eigen::Vector2d(tree.x, tree.y) - center).norm() < 0.1;
    });
    EXPECT_TRUE(found) << "no trunk reported near " << center.transpose() << " (laser frame)\n" << o.err;
  }

  // The centres PCD holds the same trunks.
  const io::Points2f centres = io::ReadPcdScan(dir + "/centres.pcd");
  ASSERT_EQ(centres.size(), trees.size());
  for (std::size_t i = 0; i < trees.size(); ++i) {
    EXPECT_NEAR(centres[i].x(), trees[i].x, 1e-4);
    EXPECT_NEAR(centres[i].y(), trees[i].y, 1e-4);
  }
}

// Example 07's table: per run, its relation error, absolute error, largest error while the laser
// is blind, and points dropped. The stage must undo most of what the arm does, and the position
// fixes must hold the blind stretch closer than the odometry alone.
TEST(Examples, CustomStageAndLikelihoodTermChangeWhatTheExampleSays) {
  const Outcome run = RunExample("07_custom_stage", "");
  ASSERT_EQ(run.status, 0) << run.err;
  std::printf("%s", run.out.c_str());
  struct Row {
    double relation = 0.0, absolute = 0.0, blind_max = 0.0, dropped = 0.0;
  };
  std::vector<Row> rows;
  std::istringstream lines(run.out);
  for (std::string line; std::getline(lines, line);) {
    std::vector<double> numbers;
    std::istringstream words(line);
    for (std::string word; words >> word;) {
      char* end = nullptr;
      const double value = std::strtod(word.c_str(), &end);
      if (end != word.c_str() && *end == '\0') numbers.push_back(value);
    }
    if (numbers.size() >= 4)
      rows.push_back({numbers[numbers.size() - 4], numbers[numbers.size() - 3], numbers[numbers.size() - 2],
                      numbers[numbers.size() - 1]});
  }
  ASSERT_EQ(rows.size(), 5u) << run.out;
  const Row &plain = rows[0], &arm = rows[1], &dropped = rows[2], &blind = rows[3], &fixed = rows[4];
  EXPECT_GT(arm.relation, 2.0 * plain.relation);
  EXPECT_GT(arm.absolute, 3.0 * plain.absolute);
  EXPECT_EQ(arm.dropped, 0.0);
  EXPECT_GT(dropped.dropped, 0.0);
  EXPECT_LT(dropped.relation, 1.5 * plain.relation);
  EXPECT_LT(dropped.absolute, 0.5 * arm.absolute);
  EXPECT_GT(blind.blind_max, 10.0 * dropped.blind_max);
  EXPECT_LT(fixed.blind_max, 0.9 * blind.blind_max);
  EXPECT_LT(fixed.relation, 0.8 * blind.relation);
  EXPECT_LT(fixed.absolute, 0.6 * blind.absolute);
}

}  // namespace
}  // namespace raslam
