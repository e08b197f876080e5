// Every accuracy figure the project publishes (README.md's results table, docs/usage.md, and
// BENCHMARKS.md's tables for ACES and Victoria Park), made again by the commands of the bench
// script that made it and held to within 10 % of the published value, both ways: a regression
// fails, and so does an improvement that the published figures do not show yet. A change that
// moves a figure on purpose moves it here, in BENCHMARKS.md (rewritten by the bench script), in
// README.md and in docs/usage.md in the same commit; PublishedFigures.AreTheOnesTheDocsQuote
// checks that they agree.
//
// Under RASLAM_TEST_SCAN_LIMIT=N (scripts/sanitize sets it) every log is cut to its first N scans:
// the runs are checked for what they write, not for their accuracy, which the Release run checks.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "raslam/eval/absolute_trajectory_error.hpp"
#include "raslam/eval/relation_metric.hpp"
#include "raslam/io/line_reader.hpp"
#include "raslam/io/trajectory_io.hpp"
#include "raslam/io/victoria_park_reader.hpp"
#include "test_support.hpp"

namespace raslam {
namespace {

namespace fs = std::filesystem;

constexpr double kTolerance = 0.10;           ///< of the published value, either way
constexpr std::size_t kAcesScans = 7374;      ///< aces/README.md
constexpr std::size_t kAcesRelations = 1279;  ///< aces/README.md: every relation has both its scans

std::optional<std::size_t> ScanLimit() {
  const char* text = std::getenv("RASLAM_TEST_SCAN_LIMIT");
  if (text == nullptr || *text == '\0') return std::nullopt;
  return static_cast<std::size_t>(std::stoul(text));
}

/// " --max-scans N" under the scan limit, else "".
std::string LimitFlag() { return ScanLimit() ? " --max-scans " + std::to_string(*ScanLimit()) : ""; }

std::string Quote(const std::string& text) { return "'" + text + "'"; }

/// Runs `raslam ARGUMENTS`; a failing run fails the test and returns false.
bool Raslam(const std::string& arguments) {
  const testing::ProgramOutcome o = testing::RunProgram("raslam", arguments);
  if (o.status == 0) return true;
  ADD_FAILURE() << "raslam " << arguments << " exited " << o.status << ":\n" << o.err;
  return false;
}

/// Within kTolerance of the published figure, either way.
::testing::AssertionResult AsPublished(const std::string& what, double measured, double published) {
  char text[256];
  std::snprintf(text, sizeof text, "%s: measured %.6g, published %.6g (held to %.6g ... %.6g)", what.c_str(), measured,
                published, published * (1.0 - kTolerance), published * (1.0 + kTolerance));
  std::printf("[ figure   ] %s\n", text);
  if (std::abs(measured - published) <= kTolerance * std::abs(published)) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << text
                                       << (measured < published
                                               ? " — better than published: put the new figure in BENCHMARKS.md "
                                                 "(its bench script), README.md, docs/usage.md and this test"
                                               : " — a regression");
}

/// The run of the fixture `name` (tests/tools/shared_run.sh, a CTest fixture: the folder is
/// $RASLAM_SHARED_RUNS/name); outside ctest, made here once per process with `arguments`.
std::string SharedRun(const std::string& name, const std::string& arguments) {
  if (const char* dir = std::getenv("RASLAM_SHARED_RUNS")) {
    const std::string out = std::string(dir) + "/" + name;
    if (fs::exists(out + "/trajectory.tum")) return out;
    ADD_FAILURE() << "the shared run " << out << " is missing: its fixture test failed";
    return out;
  }
  static std::vector<std::pair<std::string, std::string>> made;
  for (const auto& [made_name, out] : made)
    if (made_name == name) return out;
  const std::string out = testing::MakeTempDir() + "/" + name;
  Raslam(arguments + " --out " + Quote(out) + " --quiet" + LimitFlag());
  made.emplace_back(name, out);
  return out;
}

/// The ACES raslam+lc run with odometry, every output: bench/run's row and bench/localize's map.
std::string AcesRaslamLc(const std::string& log) {
  return SharedRun("aces-raslam-lc", "run " + Quote(log) + " --mode raslam+lc");
}

/// `raslam run LOG FLAGS` (and --no-odometry without odometry) into a fresh folder; a failed run
/// fails the test and gives "".
std::string RunLog(const std::string& log, const std::string& flags, bool with_odometry) {
  const std::string out = testing::MakeTempDir() + "/out";
  const bool ran = Raslam("run " + Quote(log) + " --out " + Quote(out) + " " + flags +
                          (with_odometry ? "" : " --no-odometry") + " --quiet" + LimitFlag());
  return ran ? out : "";
}

/// The relation errors of the ACES run in `out` (its trajectory.tum), every relation used; nullopt
/// when the scans are limited (the trajectory then holds exactly that many poses) or when the
/// trajectory is not one pose per scan of the log (a failure).
std::optional<eval::RelationErrors> ScoreAcesRun(const std::string& out, const std::string& relations_path) {
  const Trajectory trajectory = io::ReadTum(out + "/trajectory.tum");
  if (ScanLimit()) {
    EXPECT_EQ(trajectory.size(), *ScanLimit());
    return std::nullopt;
  }
  EXPECT_EQ(trajectory.size(), kAcesScans);
  if (trajectory.size() != kAcesScans) return std::nullopt;
  const eval::RelationErrors e = eval::EvaluateRelations(io::ReadRelations(relations_path), trajectory);
  EXPECT_EQ(e.relations_used, kAcesRelations);
  return e;
}

// ---------------------------------------------------------------------------------------------
// ACES in every mapping mode: BENCHMARKS.md, "Measured", made by bench/run
// (`raslam run aces.clf.gz --mode MODE [--no-odometry]`, then `raslam eval aces.relations`).

struct AcesModeFigure {
  const char* name;
  const char* mode;
  bool with_odometry;
  double translation_mean_meters;
  double translation_stddev_meters;
  double rotation_mean_degrees;
};

constexpr AcesModeFigure kAcesModeFigures[] = {
    {"IcpWithOdometry", "icp", true, 0.0667, 0.1280, 0.423},
    {"IcpWithoutOdometry", "icp", false, 0.2023, 0.7835, 0.639},
    {"IcpGridWithOdometry", "icp+grid", true, 0.0502, 0.0772, 0.340},
    {"IcpGridWithoutOdometry", "icp+grid", false, 0.0440, 0.0581, 0.324},
    {"RaslamWithOdometry", "raslam", true, 0.0396, 0.0370, 0.329},
    {"RaslamWithoutOdometry", "raslam", false, 0.0383, 0.0406, 0.319},
    {"RaslamLcWithOdometry", "raslam+lc", true, 0.0372, 0.0336, 0.334},
    {"RaslamLcWithoutOdometry", "raslam+lc", false, 0.0394, 0.0500, 0.323},
};

class AcesMode : public ::testing::TestWithParam<AcesModeFigure> {};

TEST_P(AcesMode, ScoresAsPublished) {
  const AcesModeFigure& figure = GetParam();
  std::string log, relations;
  RASLAM_REQUIRE_DATA("aces/aces.clf.gz", log);
  RASLAM_REQUIRE_DATA("aces/aces.relations", relations);
  const std::string out = std::string(figure.mode) == "raslam+lc" && figure.with_odometry
                              ? AcesRaslamLc(log)
                              : RunLog(log, std::string("--mode ") + figure.mode, figure.with_odometry);
  ASSERT_FALSE(out.empty());
  const std::optional<eval::RelationErrors> e = ScoreAcesRun(out, relations);
  if (!e) return;
  if (std::string(figure.mode) == "raslam+lc") {  // the loops are closed: ACES has many
    EXPECT_GT(testing::JsonNumber(testing::ReadText(out + "/report.json"), "loop_edges"), 50.0);
  }
  EXPECT_TRUE(AsPublished("translation mean (m)", e->translation_meters.mean, figure.translation_mean_meters));
  EXPECT_TRUE(AsPublished("translation std (m)", e->translation_meters.stddev, figure.translation_stddev_meters));
  EXPECT_TRUE(
      AsPublished("rotation mean (deg)", e->rotation_radians.mean * 180.0 / M_PI, figure.rotation_mean_degrees));
}

INSTANTIATE_TEST_SUITE_P(PublishedFigures, AcesMode, ::testing::ValuesIn(kAcesModeFigures),
                         [](const ::testing::TestParamInfo<AcesModeFigure>& info) { return info.param.name; });

// ---------------------------------------------------------------------------------------------
// ACES in mode raslam with the tree features off: BENCHMARKS.md, "Tree features off and on"
// (features on is the raslam row above), made by bench/features.

struct FeaturesOffFigure {
  const char* name;
  bool with_odometry;
  double translation_mean_meters;
};

constexpr FeaturesOffFigure kFeaturesOffFigures[] = {
    {"WithOdometry", true, 0.0529},  // 0.0421 before the moving-object check: the drift across revisits 600 s apart
    {"WithoutOdometry", false, 0.0368},
};

class AcesFeaturesOff : public ::testing::TestWithParam<FeaturesOffFigure> {};

TEST_P(AcesFeaturesOff, ScoresAsPublished) {
  const FeaturesOffFigure& figure = GetParam();
  std::string log, relations;
  RASLAM_REQUIRE_DATA("aces/aces.clf.gz", log);
  RASLAM_REQUIRE_DATA("aces/aces.relations", relations);
  const std::string config = testing::WriteText("features_off.yaml", "features:\n  enabled: false\n");
  const std::string out = RunLog(log, "--mode raslam --config " + Quote(config), figure.with_odometry);
  ASSERT_FALSE(out.empty());
  const std::string report = testing::ReadText(out + "/report.json");
  EXPECT_EQ(testing::JsonNumber(report, "landmarks"), 0.0) << report;  // features off: no landmark map
  const std::optional<eval::RelationErrors> e = ScoreAcesRun(out, relations);
  if (!e) return;
  EXPECT_TRUE(AsPublished("translation mean (m)", e->translation_meters.mean, figure.translation_mean_meters));
}

INSTANTIATE_TEST_SUITE_P(PublishedFigures, AcesFeaturesOff, ::testing::ValuesIn(kFeaturesOffFigures),
                         [](const ::testing::TestParamInfo<FeaturesOffFigure>& info) { return info.param.name; });

// ---------------------------------------------------------------------------------------------
// Mode localize on the ACES raslam+lc map: BENCHMARKS.md, "Localization on a saved map", made by
// bench/localize. Tracking the whole log from the known start; and the log from its middle
// scan on with no start: the scan where the pose is found and how many later poses lie more
// than 0.2 m from the mapping run's pose of the same scan.

struct LocalizeFigure {
  const char* name;
  bool with_odometry;
  double translation_mean_meters;  ///< tracked from the start
  double found_at_scan;            ///< from the middle, no start
  double poses_far_from_the_map;   ///< of the 3678 after the fix
};

constexpr LocalizeFigure kLocalizeFigures[] = {
    {"WithOdometry", true, 0.0408, 9, 1},
    {"WithoutOdometry", false, 0.0370, 9, 1},
};

class AcesLocalize : public ::testing::TestWithParam<LocalizeFigure> {};

TEST_P(AcesLocalize, TracksFromTheStartAsPublished) {
  const LocalizeFigure& figure = GetParam();
  std::string log, relations;
  RASLAM_REQUIRE_DATA("aces/aces.clf.gz", log);
  RASLAM_REQUIRE_DATA("aces/aces.relations", relations);
  const std::string out =
      RunLog(log, "--mode localize --map " + Quote(AcesRaslamLc(log)) + " --start 0,0,0", figure.with_odometry);
  ASSERT_FALSE(out.empty());
  const std::string report = testing::ReadText(out + "/report.json");
  EXPECT_EQ(testing::JsonNumber(report, "frames_lost"), 0.0) << report;
  const std::optional<eval::RelationErrors> e = ScoreAcesRun(out, relations);
  if (!e) return;
  EXPECT_TRUE(AsPublished("translation mean (m)", e->translation_meters.mean, figure.translation_mean_meters));
}

/// Writes the log from its middle laser scan on, keeping the PARAM and comment lines before it,
/// as bench/localize cuts it; returns the path.
std::string SecondHalfOf(const std::string& log) {
  std::vector<std::string> lines;
  std::vector<std::size_t> scans;
  io::LineReader reader(log, std::size_t{1} << 20);
  while (reader.ReadLine()) {
    if (reader.line().rfind("FLASER", 0) == 0 || reader.line().rfind("ROBOTLASER1", 0) == 0)
      scans.push_back(lines.size());
    lines.push_back(reader.line());
  }
  const std::size_t middle = scans.at(scans.size() / 2);
  std::string text;
  for (std::size_t i = 0; i < lines.size(); ++i)
    if (i >= middle || lines[i].rfind("PARAM", 0) == 0 || lines[i].rfind("#", 0) == 0) text += lines[i] + "\n";
  return testing::WriteText("second_half.clf", text);
}

TEST_P(AcesLocalize, FindsItselfFromTheMiddleAsPublished) {
  const LocalizeFigure& figure = GetParam();
  std::string log;
  RASLAM_REQUIRE_DATA("aces/aces.clf.gz", log);
  const std::string map = AcesRaslamLc(log);
  const std::string out = RunLog(SecondHalfOf(log), "--mode localize --map " + Quote(map), figure.with_odometry);
  ASSERT_FALSE(out.empty());
  const std::string report = testing::ReadText(out + "/report.json");
  const Trajectory track = io::ReadTum(out + "/trajectory.tum");
  if (ScanLimit()) {  // the cut map need not hold the middle of the log
    EXPECT_EQ(track.size(), *ScanLimit());
    EXPECT_GE(testing::JsonNumber(report, "searches"), 1.0) << report;
    return;
  }
  const std::size_t found = report.find("\"kind\": \"found\"");
  ASSERT_NE(found, std::string::npos) << "never found:\n" << report;
  const double found_at = testing::JsonNumber(report, "scan", found);
  const Trajectory mapped = io::ReadTum(map + "/trajectory.tum");
  ASSERT_EQ(mapped.size(), kAcesScans);
  ASSERT_EQ(track.size(), kAcesScans - kAcesScans / 2);
  std::size_t far = 0;
  for (std::size_t i = static_cast<std::size_t>(found_at); i < track.size(); ++i) {
    const StampedPose& same = mapped[kAcesScans / 2 + i];
    ASSERT_EQ(track[i].timestamp, same.timestamp);
    far += (track[i].pose.translation() - same.pose.translation()).norm() > 0.2;
  }
  EXPECT_EQ(track.size() - static_cast<std::size_t>(found_at), 3678u) << "the published figure is of 3678 poses";
  EXPECT_TRUE(AsPublished("found at scan", found_at, figure.found_at_scan));
  EXPECT_TRUE(
      AsPublished("poses more than 0.2 m from the map's", static_cast<double>(far), figure.poses_far_from_the_map));
}

INSTANTIATE_TEST_SUITE_P(PublishedFigures, AcesLocalize, ::testing::ValuesIn(kLocalizeFigures),
                         [](const ::testing::TestParamInfo<LocalizeFigure>& info) { return info.param.name; });

// ---------------------------------------------------------------------------------------------
// docs/usage.md (`raslam run DIR --format pcd`): ACES written as a PCD directory by
// examples/05_carmen_to_pcd and mapped from it in mode raslam; made by bench/pcd_directory.

constexpr double kPcdDirectoryTranslationMeanMeters = 0.0378;

TEST(PublishedFigures, AcesThroughAPcdDirectory) {
  std::string log, relations;
  RASLAM_REQUIRE_DATA("aces/aces.clf.gz", log);
  RASLAM_REQUIRE_DATA("aces/aces.relations", relations);
  const std::string dir = testing::MakeTempDir();
  const std::string limit = ScanLimit() ? " --max-scans " + std::to_string(*ScanLimit()) : "";
  const testing::ProgramOutcome convert =
      testing::RunProgram("raslam_example_05_carmen_to_pcd", Quote(log) + " " + Quote(dir + "/scans") + limit);
  ASSERT_EQ(convert.status, 0) << convert.err;
  ASSERT_TRUE(Raslam("run " + Quote(dir + "/scans") + " --format pcd --out " + Quote(dir + "/out") + " --quiet"));
  fs::remove_all(dir + "/scans");
  const std::optional<eval::RelationErrors> e = ScoreAcesRun(dir + "/out", relations);
  if (!e) return;
  EXPECT_TRUE(AsPublished("translation mean (m)", e->translation_meters.mean, kPcdDirectoryTranslationMeanMeters));
}

// ---------------------------------------------------------------------------------------------
// Victoria Park against GPS: BENCHMARKS.md, "Victoria Park", made by bench/victoria_park. Mode
// raslam (odometry and trees) depends on the particle filter's seed (2026-12-17: 1.81 ... 2.23 m
// with the speed gate over seeds 1-8), so the figure is the median over seeds 1-5; dead
// reckoning (mode icp: no scans to match) has no randomness.

struct GpsErrors {
  double speed_gate_rmse_meters = 0.0;
  double both_gates_rmse_meters = 0.0;
};

GpsErrors ScoreAgainstGps(const Trajectory& trajectory, const std::vector<eval::PositionFix>& fixes) {
  eval::AbsoluteTrajectoryOptions speed_only;
  speed_only.residual_gate_rounds = 0;
  return {eval::EvaluateAbsoluteTrajectory(trajectory, fixes, speed_only).rmse_meters,
          eval::EvaluateAbsoluteTrajectory(trajectory, fixes).rmse_meters};
}

double Median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  return values[values.size() / 2];
}

constexpr GpsErrors kVictoriaParkRaslam{2.066, 1.080};
constexpr double kVictoriaParkLandmarks = 681;  ///< confirmed, seed 1
constexpr GpsErrors kVictoriaParkDeadReckoning{93.109, 89.586};
constexpr std::size_t kVictoriaParkScans = 7230;  ///< victoria_park/README.md: scans with trees

TEST(PublishedFigures, VictoriaParkAgainstGps) {
  std::string folder, gps;
  RASLAM_REQUIRE_DATA("victoria_park", folder);
  RASLAM_REQUIRE_DATA("victoria_park/original_mat/aa3_gpsx.txt.gz", gps);
  std::vector<eval::PositionFix> fixes;
  for (const io::VictoriaParkGpsFix& fix : io::ReadVictoriaParkGps(gps))
    fixes.push_back({fix.time_seconds, fix.position_meters});
  const std::size_t expected_scans = ScanLimit() ? *ScanLimit() : kVictoriaParkScans;
  std::vector<double> speed_gate, both_gates;
  for (int seed = 1; seed <= (ScanLimit() ? 1 : 5); ++seed) {
    const std::string config =
        testing::WriteText("seed.yaml", "localization:\n  filter:\n    seed: " + std::to_string(seed) + "\n");
    const std::string out = testing::MakeTempDir() + "/out";
    ASSERT_TRUE(Raslam("run " + Quote(folder) + " --format victoria-park --out " + Quote(out) + " --config " +
                       Quote(config) + " --quiet" + LimitFlag()));
    const Trajectory trajectory = io::ReadTum(out + "/trajectory.tum");
    ASSERT_EQ(trajectory.size(), expected_scans);
    if (seed == 1 && !ScanLimit()) {
      EXPECT_TRUE(AsPublished("landmarks, seed 1",
                              testing::JsonNumber(testing::ReadText(out + "/report.json"), "landmarks"),
                              kVictoriaParkLandmarks));
    }
    const GpsErrors e = ScoreAgainstGps(trajectory, fixes);
    std::printf("  seed %d: %.3f m (speed gate), %.3f m (both gates)\n", seed, e.speed_gate_rmse_meters,
                e.both_gates_rmse_meters);
    speed_gate.push_back(e.speed_gate_rmse_meters);
    both_gates.push_back(e.both_gates_rmse_meters);
  }
  const std::string out = testing::MakeTempDir() + "/dead_reckoning";
  ASSERT_TRUE(Raslam("run " + Quote(folder) + " --format victoria-park --mode icp --out " + Quote(out) + " --quiet" +
                     LimitFlag()));
  const Trajectory dead_reckoning = io::ReadTum(out + "/trajectory.tum");
  ASSERT_EQ(dead_reckoning.size(), expected_scans);
  if (ScanLimit()) return;
  const GpsErrors odometry = ScoreAgainstGps(dead_reckoning, fixes);
  EXPECT_TRUE(AsPublished("raslam, median over 5 seeds, speed gate (m)", Median(speed_gate),
                          kVictoriaParkRaslam.speed_gate_rmse_meters));
  EXPECT_TRUE(AsPublished("raslam, median over 5 seeds, both gates (m)", Median(both_gates),
                          kVictoriaParkRaslam.both_gates_rmse_meters));
  EXPECT_TRUE(AsPublished("dead reckoning, speed gate (m)", odometry.speed_gate_rmse_meters,
                          kVictoriaParkDeadReckoning.speed_gate_rmse_meters));
  EXPECT_TRUE(AsPublished("dead reckoning, both gates (m)", odometry.both_gates_rmse_meters,
                          kVictoriaParkDeadReckoning.both_gates_rmse_meters));
}

// ---------------------------------------------------------------------------------------------
// The simulated park, tree features off and on: BENCHMARKS.md, "Tree features off and on", made
// by bench/features (`raslam demo --world park --mode raslam`, scored against the exact truth).

struct ParkFigure {
  const char* name;
  bool with_odometry;
  bool features;
  double translation_mean_meters;
};

constexpr ParkFigure kParkFigures[] = {
    {"WithOdometryFeaturesOff", true, false, 0.0043},
    {"WithOdometryFeaturesOn", true, true, 0.0039},
    {"WithoutOdometryFeaturesOff", false, false, 0.0053},
    {"WithoutOdometryFeaturesOn", false, true, 0.0044},
};

class SimulatedPark : public ::testing::TestWithParam<ParkFigure> {};

TEST_P(SimulatedPark, ScoresAsPublished) {
  const ParkFigure& figure = GetParam();
  const std::string config = testing::WriteText(
      "features.yaml", std::string("features:\n  enabled: ") + (figure.features ? "true" : "false") + "\n");
  const std::string out = testing::MakeTempDir() + "/park";
  ASSERT_TRUE(Raslam("demo --world park --mode raslam --out " + Quote(out) + " --config " + Quote(config) +
                     (figure.with_odometry ? "" : " --no-odometry")));
  const double error = testing::JsonNumber(testing::ReadText(out + "/report.json"), "translation_mean_meters");
  EXPECT_TRUE(AsPublished("translation mean (m)", error, figure.translation_mean_meters));
}

INSTANTIATE_TEST_SUITE_P(PublishedFigures, SimulatedPark, ::testing::ValuesIn(kParkFigures),
                         [](const ::testing::TestParamInfo<ParkFigure>& info) { return info.param.name; });

// ---------------------------------------------------------------------------------------------
// `raslam eval`, which bench/run scores ACES with, computes the metric as defined: here the
// relation error is computed from its definition (DESIGN.md, Kümmerle et al. 2009: e =
// (x_t1⁻¹ · x_t2) · δ*⁻¹, mean and population std of |t(e)| and |θ(e)|, and of their squares)
// straight from the text of aces.relations and of the TUM file, and compared with what the tool
// prints for the shared raslam+lc run, whole and with every tenth pose left out.

struct PlanarPose {
  double x = 0.0, y = 0.0, theta = 0.0;
};

PlanarPose Compose(const PlanarPose& a, const PlanarPose& b) {
  return {a.x + std::cos(a.theta) * b.x - std::sin(a.theta) * b.y,
          a.y + std::sin(a.theta) * b.x + std::cos(a.theta) * b.y, a.theta + b.theta};
}

PlanarPose Inverse(const PlanarPose& p) {
  return {-std::cos(p.theta) * p.x - std::sin(p.theta) * p.y, std::sin(p.theta) * p.x - std::cos(p.theta) * p.y,
          -p.theta};
}

struct MeanAndStd {
  double mean = 0.0, stddev = 0.0;
};

MeanAndStd Population(const std::vector<double>& values) {
  MeanAndStd out;
  for (const double v : values) out.mean += v / static_cast<double>(values.size());
  for (const double v : values) out.stddev += (v - out.mean) * (v - out.mean) / static_cast<double>(values.size());
  out.stddev = std::sqrt(out.stddev);
  return out;
}

/// The relation metric computed from the files' text; the JSON keys of `raslam eval --json`.
std::vector<std::pair<std::string, double>> MetricFromDefinition(const std::string& relations_path,
                                                                 const std::string& tum_path) {
  std::map<std::string, PlanarPose> poses;
  std::ifstream tum(tum_path);
  for (std::string line; std::getline(tum, line);) {
    std::istringstream f(line);
    std::string stamp;
    double x, y, z, qx, qy, qz, qw;
    if (f >> stamp >> x >> y >> z >> qx >> qy >> qz >> qw) poses[stamp] = {x, y, 2.0 * std::atan2(qz, qw)};
  }
  std::vector<double> translation, rotation, translation_squared, rotation_squared;
  double missing = 0.0;
  std::ifstream relations(relations_path);
  for (std::string line; std::getline(relations, line);) {
    std::istringstream f(line);
    std::string t1, t2;
    double x, y, z, roll, pitch, yaw;
    if (!(f >> t1 >> t2 >> x >> y >> z >> roll >> pitch >> yaw)) continue;
    if (!poses.count(t1) || !poses.count(t2)) {
      missing += 1.0;
      continue;
    }
    const PlanarPose e = Compose(Compose(Inverse(poses[t1]), poses[t2]), Inverse(PlanarPose{x, y, yaw}));
    translation.push_back(std::hypot(e.x, e.y));
    rotation.push_back(std::abs(std::remainder(e.theta, 2.0 * M_PI)));
    translation_squared.push_back(translation.back() * translation.back());
    rotation_squared.push_back(rotation.back() * rotation.back());
  }
  const MeanAndStd t = Population(translation), r = Population(rotation);
  const MeanAndStd t2 = Population(translation_squared), r2 = Population(rotation_squared);
  return {{"relations_used", static_cast<double>(translation.size())},
          {"relations_missing", missing},
          {"translation_mean_meters", t.mean},
          {"translation_stddev_meters", t.stddev},
          {"translation_squared_mean_square_meters", t2.mean},
          {"translation_squared_stddev_square_meters", t2.stddev},
          {"rotation_mean_radians", r.mean},
          {"rotation_stddev_radians", r.stddev},
          {"rotation_squared_mean_square_radians", r2.mean},
          {"rotation_squared_stddev_square_radians", r2.stddev}};
}

TEST(RaslamEval, ScoresTheAcesRunAsTheMetricIsDefined) {
  std::string log, relations;
  RASLAM_REQUIRE_DATA("aces/aces.clf.gz", log);
  RASLAM_REQUIRE_DATA("aces/aces.relations", relations);
  const std::string whole = AcesRaslamLc(log) + "/trajectory.tum";
  std::string thinned_text;
  {
    std::ifstream in(whole);
    std::size_t n = 0;
    for (std::string line; std::getline(in, line); ++n)
      if (n % 10 != 5) thinned_text += line + "\n";
  }
  const std::string thinned = testing::WriteText("thinned.tum", thinned_text);
  for (const std::string& trajectory : {whole, thinned}) {
    SCOPED_TRACE(trajectory);
    const testing::ProgramOutcome o =
        testing::RunProgram("raslam", "eval " + Quote(relations) + " " + Quote(trajectory) + " --json");
    ASSERT_EQ(o.status, 0) << o.err;
    const auto expected = MetricFromDefinition(relations, trajectory);
    for (const auto& [key, value] : expected) {
      const double printed = testing::JsonNumber(o.out, key);
      EXPECT_NEAR(printed, value, 1e-8 * std::abs(value) + 1e-15) << key << " in\n" << o.out;
    }
    if (trajectory == whole && !ScanLimit()) {
      EXPECT_EQ(expected.front().second, static_cast<double>(kAcesRelations));
    }
  }
  const auto thinned_metric = MetricFromDefinition(relations, thinned);
  EXPECT_GT(thinned_metric[1].second, 0.0) << "leaving poses out leaves relations without their scans";
}

// ---------------------------------------------------------------------------------------------
// The figures above are the ones BENCHMARKS.md's tables, README.md's results table and
// docs/usage.md's text give.

/// The text with every run of whitespace (line breaks of a paragraph included) made one space.
std::string Flattened(const std::string& text) { return std::regex_replace(text, std::regex("\\s+"), " "); }

std::string Fixed(double value, int decimals) {
  char text[32];
  std::snprintf(text, sizeof text, "%.*f", decimals, value);
  return text;
}

/// The cells of a Markdown table row, trimmed ("| a | b |" -> {"a", "b"}).
std::vector<std::string> Cells(const std::string& row) {
  std::vector<std::string> cells;
  std::istringstream fields(row);
  std::string cell;
  std::getline(fields, cell, '|');  // before the first bar
  while (std::getline(fields, cell, '|')) {
    const std::size_t first = cell.find_first_not_of(' '), last = cell.find_last_not_of(' ');
    cells.push_back(first == std::string::npos ? "" : cell.substr(first, last - first + 1));
  }
  if (!cells.empty() && cells.back().empty()) cells.pop_back();  // after the last bar
  return cells;
}

/// The rows (as cells) of the first table of `markdown` whose header line contains `header`.
std::vector<std::vector<std::string>> TableRows(const std::string& markdown, const std::string& header) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream lines(markdown);
  bool in_table = false;
  for (std::string line; std::getline(lines, line);) {
    if (!in_table) {
      in_table = line.rfind("| ", 0) == 0 && line.find(header) != std::string::npos;
      continue;
    }
    if (line.rfind("|", 0) != 0) break;
    if (line.rfind("| ---", 0) != 0) rows.push_back(Cells(line));
  }
  return rows;
}

/// The cells of the row of `rows` whose first cells are `key` (empty when there is none).
std::vector<std::string> Row(const std::vector<std::vector<std::string>>& rows, const std::vector<std::string>& key) {
  for (const auto& row : rows)
    if (row.size() >= key.size() && std::equal(key.begin(), key.end(), row.begin())) return row;
  return {};
}

std::string Cell(const std::vector<std::string>& row, std::size_t column) {
  return column < row.size() ? row[column] : "(no such cell)";
}

TEST(PublishedFigures, AreTheOnesTheDocsQuote) {
  const std::string benchmarks = testing::ReadText(std::string(RASLAM_SOURCE_DIR) + "/BENCHMARKS.md");
  const std::string readme = testing::ReadText(std::string(RASLAM_SOURCE_DIR) + "/README.md");
  const std::string usage = Flattened(testing::ReadText(std::string(RASLAM_SOURCE_DIR) + "/docs/usage.md"));
  ASSERT_FALSE(benchmarks.empty());
  ASSERT_FALSE(readme.empty());
  ASSERT_FALSE(usage.empty());
  const auto yes_no = [](bool b) { return std::string(b ? "yes" : "no"); };
  const auto with_without = [](bool b) { return std::string(b ? "with" : "without"); };

  const auto measured = TableRows(benchmarks, "| log | mode | odometry |");
  for (const AcesModeFigure& f : kAcesModeFigures) {
    const auto row = Row(measured, {"ACES", f.mode, yes_no(f.with_odometry)});
    EXPECT_EQ(Cell(row, 9), Fixed(f.translation_mean_meters, 4) + " ± " + Fixed(f.translation_stddev_meters, 4))
        << f.name;
    EXPECT_EQ(Cell(row, 10), Fixed(f.rotation_mean_degrees, 3)) << f.name;
  }
  const auto features = TableRows(benchmarks, "| input | odometry | trans err, features off (m) |");
  for (const FeaturesOffFigure& f : kFeaturesOffFigures) {
    const auto row = Row(features, {"ACES", with_without(f.with_odometry)});
    EXPECT_EQ(Cell(row, 2), Fixed(f.translation_mean_meters, 4)) << f.name;
    // Features on is mode raslam's row.
    const auto on = std::find_if(
        std::begin(kAcesModeFigures), std::end(kAcesModeFigures),
        [&](const AcesModeFigure& m) { return std::string(m.mode) == "raslam" && m.with_odometry == f.with_odometry; });
    EXPECT_EQ(Cell(row, 3), Fixed(on->translation_mean_meters, 4)) << f.name;
  }
  for (const ParkFigure& f : kParkFigures) {
    const auto row = Row(features, {"simulated park", with_without(f.with_odometry)});
    EXPECT_EQ(Cell(row, f.features ? 3 : 2), Fixed(f.translation_mean_meters, 4)) << f.name;
  }
  const auto tracking = TableRows(benchmarks, "| odometry | trans err mean (m) | scans lost |");
  const auto relocalizing = TableRows(benchmarks, "| odometry | found at |");
  for (const LocalizeFigure& f : kLocalizeFigures) {
    const auto row = Row(tracking, {yes_no(f.with_odometry)});
    EXPECT_EQ(Cell(row, 1), Fixed(f.translation_mean_meters, 4)) << f.name;
    EXPECT_EQ(Cell(row, 2), "0") << f.name;
    const auto found = Row(relocalizing, {yes_no(f.with_odometry)});
    EXPECT_EQ(Cell(found, 1).rfind("scan " + Fixed(f.found_at_scan, 0) + " ", 0), 0u)
        << f.name << ": " << Cell(found, 1);
    EXPECT_EQ(Cell(found, 2), Fixed(f.poses_far_from_the_map, 0) + " of 3678") << f.name;
  }
  const auto victoria_park = TableRows(benchmarks, "| run | ATE RMSE, speed gate");
  const auto raslam_row = Row(victoria_park, {"raslam (odometry + trees)"});
  EXPECT_EQ(Cell(raslam_row, 1).rfind(Fixed(kVictoriaParkRaslam.speed_gate_rmse_meters, 3), 0), 0u)
      << Cell(raslam_row, 1);
  EXPECT_EQ(Cell(raslam_row, 2).rfind(Fixed(kVictoriaParkRaslam.both_gates_rmse_meters, 3), 0), 0u)
      << Cell(raslam_row, 2);
  EXPECT_EQ(Cell(raslam_row, 4), Fixed(kVictoriaParkLandmarks, 0));
  const auto odometry_row = Row(victoria_park, {"dead reckoning (odometry alone)"});
  EXPECT_EQ(Cell(odometry_row, 1), Fixed(kVictoriaParkDeadReckoning.speed_gate_rmse_meters, 3));
  EXPECT_EQ(Cell(odometry_row, 2), Fixed(kVictoriaParkDeadReckoning.both_gates_rmse_meters, 3));

  const auto aces = [](const char* mode, bool with_odometry) {
    for (const AcesModeFigure& f : kAcesModeFigures)
      if (std::string(f.mode) == mode && f.with_odometry == with_odometry) return Fixed(f.translation_mean_meters, 4);
    return std::string("?");
  };

  // README.md's results table: every row there, with the figure this test holds.
  const auto results = TableRows(readme, "| data | mode | odometry | error |");
  EXPECT_EQ(results.size(), 8u) << "README.md's results table has rows this test does not check, or lacks some";
  for (const char* mode : {"raslam", "raslam+lc"}) {
    for (const bool with_odometry : {true, false}) {
      const std::string odometry = with_without(with_odometry);
      const auto row = Row(results, {"ACES, relation error", "`" + std::string(mode) + "`", odometry});
      EXPECT_EQ(Cell(row, 3), aces(mode, with_odometry) + " m") << "README.md: ACES " << mode << " " << odometry;
    }
  }
  for (const LocalizeFigure& f : kLocalizeFigures) {
    const auto row =
        Row(results, {"ACES on its own `raslam+lc` map, relation error", "`localize`", with_without(f.with_odometry)});
    EXPECT_EQ(Cell(row, 3), Fixed(f.translation_mean_meters, 4) + " m") << "README.md: localize " << f.name;
  }
  const auto gps_row = Row(results, {"Victoria Park, ATE RMSE against GPS", "`raslam` (tree detections)", "with"});
  EXPECT_EQ(Cell(gps_row, 3), Fixed(kVictoriaParkRaslam.speed_gate_rmse_meters, 2) + " m")
      << "README.md: Victoria Park";
  const auto dead_reckoning_row =
      Row(results, {"Victoria Park, ATE RMSE against GPS", "dead reckoning (mode `icp`, no scans)", "with"});
  EXPECT_EQ(Cell(dead_reckoning_row, 3), Fixed(kVictoriaParkDeadReckoning.speed_gate_rmse_meters, 1) + " m")
      << "README.md: Victoria Park dead reckoning";

  // docs/usage.md quotes some of them in its text.
  const std::vector<std::string> quotes = {
      "On ACES `raslam` reaches " + aces("raslam", true) + " m with odometry and " + aces("raslam", false) +
          " m without",
      "ACES " + aces("raslam+lc", true) + " m with odometry and " + aces("raslam+lc", false) + " m without",
      "ACES on its own raslam+lc map scores " + Fixed(kLocalizeFigures[0].translation_mean_meters, 4) + " m",
      "and " + Fixed(kLocalizeFigures[1].translation_mean_meters, 4) + " m at",
      "finds itself after " + Fixed(kLocalizeFigures[0].found_at_scan, 0) + " scans",
      "ACES through it scores " + Fixed(kPcdDirectoryTranslationMeanMeters, 4) + " m in mode raslam",
      Fixed(kVictoriaParkRaslam.speed_gate_rmse_meters, 2) + " m RMSE against GPS",
  };
  for (const std::string& quote : quotes) EXPECT_NE(usage.find(quote), std::string::npos) << "docs/usage.md: " << quote;
}

}  // namespace
}  // namespace raslam
