// Runs the built `raslam` executable as a user would and checks exit codes, messages and outputs.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "raslam/eval/relation_metric.hpp"
#include "raslam/io/pcd_scan.hpp"
#include "raslam/io/trajectory_io.hpp"
#include "raslam/sim/simulator.hpp"
#include "test_support.hpp"

namespace raslam {
namespace {

namespace fs = std::filesystem;

using Outcome = testing::ProgramOutcome;

Outcome RunTool(const std::string& arguments) { return testing::RunProgram("raslam", arguments); }

std::string Flaser(double t, double x) {
  std::ostringstream line;
  line << "FLASER 180";
  for (int i = 0; i < 180; ++i) line << ' ' << (2.0 + 0.01 * i);
  line << ' ' << x << " 0 0 " << x << " 0 0 " << t << " nohost " << t << "\n";
  return line.str();
}

bool IsEmptyDirectory(const std::string& dir) {
  return fs::is_directory(dir) && fs::directory_iterator(dir) == fs::directory_iterator();
}

TEST(Cli, NoArgumentsIsAUsageError) {
  const Outcome o = RunTool("");
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("usage"), std::string::npos) << o.err;
}

TEST(Cli, UnknownModeIsAUsageError) {
  const std::string dir = testing::MakeTempDir();
  const std::string log = testing::WriteText("log.clf", Flaser(1.0, 0.0));
  EXPECT_EQ(RunTool("run " + log + " --out " + dir + "/out --mode teleport").status, 2);
}

TEST(Cli, MalformedLogGivesOneLineWithFileAndLineAndLeavesOutputEmpty) {
  const std::string dir = testing::MakeTempDir();
  std::string text = "# a comment\n" + Flaser(1.0, 0.0) + Flaser(1.2, 0.01);
  text += "FLASER 180 1.0 2.0 nonsense\n";
  const std::string log = testing::WriteText("bad.clf", text);
  const std::string out = dir + "/out";
  const Outcome o = RunTool("run " + log + " --out " + out + " --quiet");
  EXPECT_EQ(o.status, 1);
  EXPECT_EQ(o.err.rfind("raslam: error: " + log + ":4: ", 0), 0u) << o.err;
  EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1) << o.err;
  EXPECT_TRUE(!fs::exists(out) || IsEmptyDirectory(out)) << "output left in " << out;
}

TEST(Cli, UnreadableLogIsAnError) {
  const Outcome o = RunTool("run /nonexistent/log.clf --out " + testing::MakeTempDir() + "/out");
  EXPECT_EQ(o.status, 1);
  EXPECT_EQ(o.err.rfind("raslam: error: /nonexistent/log.clf", 0), 0u) << o.err;
}

TEST(Cli, RunWritesTrajectoryWithExactTimestampsAndReport) {
  const std::string dir = testing::MakeTempDir();
  std::string text;
  for (int k = 0; k < 20; ++k) text += Flaser(10.5 + 0.25 * k, 0.0);
  const std::string log = testing::WriteText("still.clf", text);
  const std::string out = dir + "/out";
  const Outcome o = RunTool("run " + log + " --out " + out + " --quiet");
  ASSERT_EQ(o.status, 0) << o.err;
  std::ifstream trajectory(out + "/trajectory.tum");
  std::string first_stamp;
  trajectory >> first_stamp;
  EXPECT_EQ(first_stamp, "10.5");
  std::stringstream report;
  report << std::ifstream(out + "/report.json").rdbuf();
  EXPECT_NE(report.str().find("\"scans\": 20"), std::string::npos) << report.str();
  EXPECT_NE(report.str().find("\"real_time_factor\""), std::string::npos);
  // Exactly the outputs: no staging folder or temporary file left behind.
  std::set<std::string> names;
  for (const auto& entry : fs::directory_iterator(out)) names.insert(entry.path().filename().string());
  EXPECT_EQ(names, (std::set<std::string>{"landmarks.csv", "map.bt", "map.pgm", "map.png", "map.yaml", "options.yaml",
                                          "report.json", "trajectory.tum"}));
  EXPECT_NE(testing::ReadText(out + "/map.yaml").find("image: map.pgm"), std::string::npos)
      << testing::ReadText(out + "/map.yaml");
}

// The first command of the README: the demo needs no data and scores itself against the exact
// truth it writes. What it prints and reports is recomputed here from the two files it writes,
// and the filter must beat the odometry it starts from by a clear margin.
TEST(Cli, DemoRunsWithoutDataAndReportsItsError) {
  const std::string out = testing::MakeTempDir() + "/demo";
  const Outcome o = RunTool("demo --out " + out);
  ASSERT_EQ(o.status, 0) << o.err;
  for (const char* file : {"trajectory.tum", "ground_truth.tum", "options.yaml", "report.json", "map.pgm", "map.yaml",
                           "map.bt", "map.png", "landmarks.csv"}) {
    EXPECT_GT(fs::exists(out + "/" + file) ? fs::file_size(out + "/" + file) : 0u, 0u) << file;
  }
  const Trajectory estimate = io::ReadTum(out + "/trajectory.tum");
  const Trajectory truth = io::ReadTum(out + "/ground_truth.tum");
  ASSERT_EQ(estimate.size(), truth.size());
  ASSERT_GT(truth.size(), 1000u);
  for (std::size_t i = 0; i < truth.size(); ++i) ASSERT_EQ(estimate[i].timestamp, truth[i].timestamp) << i;
  const std::vector<Relation> relations = sim::RelationsFromTruth(truth);
  const eval::RelationErrors e = eval::EvaluateRelations(relations, estimate);
  EXPECT_NE(o.out.find("relations used " + std::to_string(relations.size()) + ", missing 0"), std::string::npos)
      << o.out;
  char printed[64];
  std::snprintf(printed, sizeof printed, "translation  abs %.4f ± %.4f m", e.translation_meters.mean,
                e.translation_meters.stddev);
  EXPECT_NE(o.out.find(printed), std::string::npos) << "expected '" << printed << "' in\n" << o.out;
  const std::string report = testing::ReadText(out + "/report.json");
  const std::size_t at = report.find("\"translation_mean_meters\": ");
  ASSERT_NE(at, std::string::npos) << report;
  EXPECT_NEAR(std::strtod(report.c_str() + at + 27, nullptr), e.translation_meters.mean, 1e-4);
  const std::size_t odometry_at = o.out.find("(odometry alone: translation ");
  ASSERT_NE(odometry_at, std::string::npos) << o.out;
  const double odometry_error = std::strtod(o.out.c_str() + odometry_at + 29, nullptr);
  EXPECT_LT(e.translation_meters.mean, 0.5 * odometry_error) << o.out;
}

TEST(Cli, ConfigDefaultsRoundTripsThroughConfigFlag) {
  const std::string dir = testing::MakeTempDir();
  const Outcome defaults = RunTool("config --defaults");
  ASSERT_EQ(defaults.status, 0);
  const std::string config = testing::WriteText("defaults.yaml", defaults.out);
  const std::string log = testing::WriteText("log.clf", Flaser(1.0, 0.0) + Flaser(1.2, 0.0));
  EXPECT_EQ(RunTool("run " + log + " --out " + dir + "/out --quiet --config " + config).status, 0);
  const std::string bad = testing::WriteText("bad.yaml", "submap:\n  nonsense: 1\n");
  const Outcome rejected = RunTool("run " + log + " --out " + dir + "/out2 --config " + bad);
  EXPECT_EQ(rejected.status, 1);
  EXPECT_NE(rejected.err.find(bad + ":2: unknown option 'submap.nonsense'"), std::string::npos) << rejected.err;
  // A value out of range is an error even where this mode does not use it.
  const std::string range = testing::WriteText("range.yaml", "relocalization:\n  global:\n    min_probability: 2\n");
  const Outcome out_of_range = RunTool("run " + log + " --out " + dir + "/out3 --quiet --config " + range);
  EXPECT_EQ(out_of_range.status, 1);
  EXPECT_NE(out_of_range.err.find(range), std::string::npos) << out_of_range.err;
  EXPECT_NE(out_of_range.err.find("min_probability must be in (0.5, 1]"), std::string::npos) << out_of_range.err;
  EXPECT_FALSE(fs::exists(dir + "/out3"));
}

// A run's --out is enough to reuse it: its options.yaml reproduces the run through --config, and
// its map.bt is what --mode localize reads.
TEST(Cli, SavedOutputsAreReusedByConfigAndLocalize) {
  const std::string log = testing::FixtureDir() + "/carmen/aces_head.clf";
  const std::string dir = testing::MakeTempDir();
  const std::string config = testing::WriteText("changed.yaml", "submap:\n  max_scans: 7\n");
  const Outcome first = RunTool("run " + log + " --out " + dir + "/map --quiet --config " + config);
  ASSERT_EQ(first.status, 0) << first.err;
  const std::string options = testing::ReadText(dir + "/map/options.yaml");
  EXPECT_NE(options.find("# mode: raslam\n"), std::string::npos) << options;
  EXPECT_NE(options.find("max_scans: 7  # count; default "), std::string::npos) << options;
  const Outcome again =
      RunTool("run " + log + " --out " + dir + "/again --quiet --config " + dir + "/map/options.yaml");
  ASSERT_EQ(again.status, 0) << again.err;
  EXPECT_EQ(testing::ReadText(dir + "/again/trajectory.tum"), testing::ReadText(dir + "/map/trajectory.tum"));

  const std::string map_before = testing::ReadText(dir + "/map/map.bt");
  const Outcome localized =
      RunTool("run " + log + " --out " + dir + "/loc --mode localize --map " + dir + "/map --start 0,0,0");
  ASSERT_EQ(localized.status, 0) << localized.err;
  EXPECT_NE(localized.out.find("localization: "), std::string::npos) << localized.out;
  const std::string report = testing::ReadText(dir + "/loc/report.json");
  EXPECT_NE(report.find("\"mode\": \"localize\""), std::string::npos) << report;
  EXPECT_NE(report.find("\"frames_lost\": 0"), std::string::npos) << report;
  const std::string localized_path = testing::ReadText(dir + "/loc/trajectory.tum");
  const std::string mapped_path = testing::ReadText(dir + "/map/trajectory.tum");
  EXPECT_GT(mapped_path.size(), 0u);
  EXPECT_EQ(std::count(localized_path.begin(), localized_path.end(), '\n'),
            std::count(mapped_path.begin(), mapped_path.end(), '\n'));
  EXPECT_FALSE(fs::exists(dir + "/loc/map.bt"));  // the map is not written again: it did not change
  EXPECT_EQ(testing::ReadText(dir + "/map/map.bt"), map_before);
}

// --resume goes on mapping in a saved map with the saved options: the outputs hold the whole map.
TEST(Cli, ResumeContinuesTheSavedMap) {
  const std::string log = testing::FixtureDir() + "/carmen/aces_head.clf";
  const std::string dir = testing::MakeTempDir();
  ASSERT_EQ(RunTool("run " + log + " --out " + dir + "/first --quiet").status, 0);
  const Outcome resumed =
      RunTool("run " + log + " --out " + dir + "/second --quiet --resume " + dir + "/first --start 0,0,0");
  ASSERT_EQ(resumed.status, 0) << resumed.err;
  EXPECT_NE(resumed.out.find("localization: 8 scans tracked on the map, 0 lost"), std::string::npos) << resumed.out;
  for (const char* name : {"map.bt", "map.pgm", "landmarks.csv", "options.yaml", "trajectory.tum"})
    EXPECT_TRUE(fs::exists(dir + "/second/" + name)) << name;
  const Outcome lc =
      RunTool("run " + log + " --out " + dir + "/third --quiet --mode raslam+lc --resume " + dir + "/first");
  EXPECT_EQ(lc.status, 1);
  EXPECT_NE(lc.err.find("raslam+lc cannot go on in a saved map"), std::string::npos) << lc.err;
  EXPECT_FALSE(fs::exists(dir + "/third/trajectory.tum"));
}

TEST(Cli, LocalizeArgumentsAreChecked) {
  const std::string log = testing::FixtureDir() + "/carmen/aces_head.clf";
  const std::string dir = testing::MakeTempDir();
  EXPECT_EQ(RunTool("run " + log + " --out " + dir + "/a --mode localize").status, 2);
  EXPECT_EQ(RunTool("run " + log + " --out " + dir + "/b --map " + dir).status, 2);
  EXPECT_EQ(RunTool("run " + log + " --out " + dir + "/c --mode localize --map " + dir + " --start 1,2").status, 2);
  const Outcome missing = RunTool("run " + log + " --out " + dir + "/d --mode localize --map " + dir + "/nowhere");
  EXPECT_EQ(missing.status, 1);
  EXPECT_NE(missing.err.find(dir + "/nowhere/map.bt"), std::string::npos) << missing.err;
  EXPECT_EQ(std::count(missing.err.begin(), missing.err.end(), '\n'), 1) << missing.err;
  EXPECT_FALSE(fs::exists(dir + "/d/trajectory.tum"));
}

// --format pcd: a folder of PCD scans named by their times runs like the CARMEN log they came
// from (the same beams: 1-degree scans binned back at 1 degree), odometry from odometry.tum.
TEST(Cli, RunReadsAFolderOfPcdScans) {
  const std::string dir = testing::MakeTempDir();
  fs::create_directories(dir + "/scans");
  std::string text, tum;
  for (int k = 0; k < 20; ++k) {
    text += Flaser(10.5 + 0.25 * k, 0.05 * k);
    io::Points2f points;
    for (int i = 0; i < 180; ++i) {
      const double angle = (-90.0 + i) * M_PI / 180.0, range = 2.0 + 0.01 * i;
      points.emplace_back(static_cast<float>(range * std::cos(angle)), static_cast<float>(range * std::sin(angle)));
    }
    std::ostringstream name;
    name << 10.5 + 0.25 * k;
    io::WritePcdScan(dir + "/scans/" + name.str() + ".pcd", points);
    std::ostringstream pose;
    pose << name.str() << ' ' << 0.05 * k << " 0 0 0 0 0 1\n";
    tum += pose.str();
  }
  std::ofstream(dir + "/scans/odometry.tum") << tum;
  const std::string log = testing::WriteText("moving.clf", text);
  ASSERT_EQ(RunTool("run " + log + " --out " + dir + "/carmen --quiet").status, 0);
  const Outcome pcd = RunTool("run " + dir + "/scans --format pcd --out " + dir + "/pcd --quiet");
  ASSERT_EQ(pcd.status, 0) << pcd.err;
  EXPECT_NE(pcd.out.find("20 scans"), std::string::npos) << pcd.out;
  const std::string report = testing::ReadText(dir + "/pcd/report.json");
  EXPECT_NE(report.find("\"times_from\": \"file names\""), std::string::npos) << report;
  EXPECT_NE(report.find("\"scans_with_odometry\": 20"), std::string::npos) << report;
  // The same stamps, and the same poses to the millimetre.
  std::ifstream a(dir + "/carmen/trajectory.tum"), b(dir + "/pcd/trajectory.tum");
  std::string line_a, line_b;
  int lines = 0;
  while (std::getline(a, line_a) && std::getline(b, line_b)) {
    std::istringstream fa(line_a), fb(line_b);
    std::string stamp_a, stamp_b;
    double xa = 0, ya = 0, xb = 0, yb = 0;
    fa >> stamp_a >> xa >> ya;
    fb >> stamp_b >> xb >> yb;
    EXPECT_EQ(stamp_a, stamp_b);
    EXPECT_NEAR(xa, xb, 1e-3) << stamp_a;
    EXPECT_NEAR(ya, yb, 1e-3) << stamp_a;
    ++lines;
  }
  EXPECT_EQ(lines, 20);
}

TEST(Cli, MaxScansReadsTheFirstScansOnly) {
  std::string text;
  for (int k = 0; k < 20; ++k) text += Flaser(10.5 + 0.25 * k, 0.0);
  const std::string log = testing::WriteText("still.clf", text);
  const std::string out = testing::MakeTempDir() + "/out";
  const Outcome o = RunTool("run " + log + " --out " + out + " --max-scans 5 --quiet");
  ASSERT_EQ(o.status, 0) << o.err;
  EXPECT_NE(o.out.find("5 scans"), std::string::npos) << o.out;
  EXPECT_EQ(io::ReadTum(out + "/trajectory.tum").size(), 5u);
  for (const char* bad : {"0", "-3", "5x", ""}) {
    const Outcome rejected = RunTool("run " + log + " --out " + out + "2 --max-scans '" + bad + "'");
    EXPECT_EQ(rejected.status, 2) << bad;
    EXPECT_NE(rejected.err.find("--max-scans needs a count >= 1"), std::string::npos) << rejected.err;
    EXPECT_FALSE(fs::exists(out + "2"));
  }
}

// Issue 17: report.json gives the latency of one scan and loop closure's steps; --scan-times
// adds scan_times.csv, one row per scan whose stage times sum to no more than its whole time.
TEST(Cli, ScanTimesAndLatency) {
  std::string text;
  for (int k = 0; k < 30; ++k) text += Flaser(10.5 + 0.25 * k, 0.0);
  const std::string log = testing::WriteText("still.clf", text);
  const std::string out = testing::MakeTempDir() + "/out";
  const Outcome o = RunTool("run " + log + " --out " + out + " --mode raslam+lc --scan-times --quiet");
  ASSERT_EQ(o.status, 0) << o.err;
  const std::string report = testing::ReadText(out + "/report.json");
  for (const char* key : {"\"scan_latency\"", "\"p99_seconds\"", "\"max_scan\"", "\"last_over_first_tenth\"",
                          "\"loop_closure_steps\"", "\"verification_seconds\"", "\"map_rebuilds\""})
    EXPECT_NE(report.find(key), std::string::npos) << key << " in " << report;
  std::istringstream csv(testing::ReadText(out + "/scan_times.csv"));
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("scan,seconds,preprocess_seconds,", 0), 0u) << header;
  EXPECT_NE(header.find(",loop_closure_seconds"), std::string::npos) << header;
  int rows = 0;
  for (std::string line; std::getline(csv, line); ++rows) {
    std::istringstream fields(line);
    std::string field;
    std::getline(fields, field, ',');
    EXPECT_EQ(field, std::to_string(rows));
    std::getline(fields, field, ',');
    const double whole = std::stod(field);
    double stages = 0.0;
    while (std::getline(fields, field, ',')) stages += std::stod(field);
    EXPECT_LE(stages, whole + 1e-6) << line;
  }
  EXPECT_EQ(rows, 30);
  const Outcome without = RunTool("run " + log + " --out " + out + "2 --quiet");
  ASSERT_EQ(without.status, 0) << without.err;
  EXPECT_FALSE(fs::exists(out + "2/scan_times.csv"));
}

TEST(Cli, UnknownFormatIsAUsageError) {
  const std::string log = testing::WriteText("log.clf", Flaser(1.0, 0.0));
  const Outcome o = RunTool("run " + log + " --out " + testing::MakeTempDir() + "/out --format rosbag");
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("unknown --format 'rosbag'"), std::string::npos) << o.err;
}

TEST(Cli, RunReadsTheVictoriaParkFolder) {
  const std::string out = testing::MakeTempDir() + "/out";
  const Outcome o = RunTool("run '" + testing::FixtureDir() +
                            "/victoria_park' --format victoria-park --mode icp --out " + out + " --quiet");
  ASSERT_EQ(o.status, 0) << o.err;
  std::ifstream trajectory(out + "/trajectory.tum");
  std::string first_stamp;
  double x = 0.0, y = 0.0;
  trajectory >> first_stamp >> x >> y;
  EXPECT_EQ(first_stamp, "21.819");  // aa3 time
  EXPECT_NEAR(x, 3.78, 1e-6);        // the car is parked: the laser at its mounting
  EXPECT_NEAR(y, 0.5, 1e-6);
  const std::string report = testing::ReadText(out + "/report.json");
  EXPECT_NE(report.find("\"tree_detections\": 25"), std::string::npos) << report;
  EXPECT_NE(report.find("\"time_offset_seconds\": 20.967"), std::string::npos) << report;
  EXPECT_FALSE(fs::exists(out + "/map.pgm"));  // no raw scans, no grid
}

TEST(Cli, EvalGpsAlignsTheTrajectoryAndGatesAJump) {
  // The trajectory drives 10 m along x from 100 s; the GPS sees it turned by 90 degrees and
  // moved by (10, 20), every 200 ms, with one fix 50 m off.
  std::string tum;
  for (int k = 0; k <= 20; ++k)
    tum += std::to_string(100.0 + 0.5 * k) + " " + std::to_string(0.5 * k) + " 0 0 0 0 0 1\n";
  std::string gps = "# timeGps_ms Lo_m La_m\n";
  for (int k = 0; k <= 50; ++k) {
    const double along = 0.2 * k;
    gps += std::to_string(100000 + 200 * k) + " 10 " + std::to_string(20.0 + along + (k == 30 ? 50.0 : 0.0)) + "\n";
  }
  const std::string trajectory = testing::WriteText("trajectory.tum", tum);
  const std::string fixes = testing::WriteText("gps.txt", gps);
  const Outcome json = RunTool("eval --gps " + fixes + " " + trajectory + " --json");
  ASSERT_EQ(json.status, 0) << json.err;
  EXPECT_NE(json.out.find("\"used\": 50"), std::string::npos) << json.out;
  EXPECT_NE(json.out.find("\"gated\": 1"), std::string::npos) << json.out;
  EXPECT_NE(json.out.find("\"gated_by_speed\": 1"), std::string::npos) << json.out;
  EXPECT_NE(json.out.find("\"theta_radians\": 1.5707963"), std::string::npos) << json.out;
  const Outcome text = RunTool("eval --gps " + fixes + " " + trajectory);
  ASSERT_EQ(text.status, 0) << text.err;
  EXPECT_NE(text.out.find("used 50, gated 1"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("rmse 0.000 m"), std::string::npos) << text.out;
  EXPECT_EQ(RunTool("eval --gps " + fixes).status, 2);
}

// Issue 6, bad input end to end: each case gives one line on stderr naming the file (and the line
// where there is one), exit status 1, and no output in --out. docs/faults.md's table lists them.
struct BadInput {
  std::string name;
  std::string command;        ///< the raslam arguments; OUT stands for the output directory
  std::string shell_prefix;   ///< run before raslam in the same shell (ulimit)
  std::string stdout_target;  ///< where stdout goes ("" = a file)
  std::string message;        ///< expected in the error line
};

Outcome RunShell(const BadInput& input, const std::string& out) {
  std::string arguments = input.command;
  for (std::size_t at; (at = arguments.find("OUT")) != std::string::npos;) arguments.replace(at, 3, out);
  const std::string dir = testing::MakeTempDir();
  const std::string target = input.stdout_target.empty() ? dir + "/out" : input.stdout_target;
  const std::string command = "bash -c \"" + input.shell_prefix + " '" + testing::BinDir() + "/raslam' " + arguments +
                              " >'" + target + "' 2>'" + dir + "/err' </dev/null\"";
  const int raw = std::system(command.c_str());
  Outcome outcome;
  outcome.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  std::stringstream err;
  err << std::ifstream(dir + "/err").rdbuf();
  outcome.err = err.str();
  return outcome;
}

std::string GzipOf(const std::string& name, const std::string& text) {
  const std::string plain = testing::WriteText(name, text);
  EXPECT_EQ(std::system(("gzip -f '" + plain + "'").c_str()), 0);
  return plain + ".gz";
}

TEST(Cli, BadInputsGiveOneLineExitOneAndNoOutput) {
  std::string log_text;
  for (int i = 0; i < 300; ++i) log_text += Flaser(1.0 + 0.1 * i, 0.001 * i);  // outputs > ulimit -f 8
  const std::string good = testing::WriteText("good.clf", log_text);

  const std::string gz = GzipOf("whole.clf", log_text);
  std::string compressed = testing::ReadText(gz);
  compressed.resize(compressed.size() / 2);
  const std::string truncated = testing::WriteText("truncated.clf.gz", compressed);

  std::string garbage = Flaser(1.0, 0.0);
  for (int i = 0; i < 4096; ++i) garbage += static_cast<char>((i * 37 + 11) % 256);
  const std::string binary = testing::WriteText("garbage.clf", garbage);
  const std::string huge =
      testing::WriteText("huge.clf", Flaser(1.0, 0.0) + "FLASER 180 " + std::string(2 << 20, '1') + "\n");
  std::string wrong_count = Flaser(1.0, 0.0) + Flaser(1.1, 0.0);
  wrong_count.replace(wrong_count.find("FLASER 180", 5), 10, "FLASER 181");
  const std::string beams = testing::WriteText("beams.clf", wrong_count);
  const std::string config = testing::WriteText("bad.yaml", "scan_match:\n  gap_secondz: 2\n");
  const std::string not_a_directory = testing::WriteText("plain_file", "x");

  const std::vector<BadInput> cases = {
      {"truncated gzip", "run " + truncated + " --out OUT --quiet", "", "", truncated + ":"},
      {"binary garbage", "run " + binary + " --out OUT --quiet", "", "", binary + ":2: binary data"},
      {"a huge line", "run " + huge + " --out OUT --quiet", "", "", huge + ":2: line longer than"},
      {"a wrong beam count", "run " + beams + " --out OUT --quiet", "", "", beams + ":2: FLASER: expected"},
      {"an unknown config key", "run " + good + " --out OUT --quiet --config " + config, "", "",
       config + ":2: unknown option 'scan_match.gap_secondz'"},
      {"--out that cannot be created", "run " + good + " --out " + not_a_directory + "/out --quiet", "", "",
       not_a_directory + "/out: cannot create the output directory"},
      {"a full disk (stdout on /dev/full)", "run " + good + " --out OUT", "", "/dev/full",
       "standard output: cannot write: No space left on device"},
      {"a file that cannot be written (ulimit -f)", "run " + good + " --out OUT --quiet", "ulimit -f 8; trap '' XFSZ;",
       "", "cannot write: File too large"},
  };
  for (const BadInput& input : cases) {
    SCOPED_TRACE(input.name);
    const std::string out = testing::MakeTempDir() + "/out";
    const Outcome o = RunShell(input, out);
    EXPECT_EQ(o.status, 1);
    EXPECT_EQ(o.err.rfind("raslam: error: ", 0), 0u) << o.err;
    EXPECT_NE(o.err.find(input.message), std::string::npos) << o.err;
    EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1) << o.err;
    EXPECT_TRUE(!fs::exists(out) || IsEmptyDirectory(out)) << "output left in " << out;
  }
  // The good log itself runs.
  const std::string out = testing::MakeTempDir() + "/out";
  EXPECT_EQ(RunShell({"good", "run " + good + " --out OUT --quiet", "", "", ""}, out).status, 0);
  EXPECT_TRUE(fs::exists(out + "/trajectory.tum"));
}

// Determinism: the same log and seed give byte-identical outputs on repeated runs. MIT-CSAIL's
// first 400 scans in raslam+lc: every stage runs, loop edges are kept (14) and the graph is
// optimized (11 times).
TEST(Cli, SameLogSameOutputsByteForByte) {
  std::string log;
  RASLAM_REQUIRE_DATA("mit-csail/mit-csail.clf.gz", log);
  std::array<std::string, 2> outs;
  for (std::string& out : outs) {
    out = testing::MakeTempDir() + "/out";
    ASSERT_EQ(RunTool("run " + log + " --mode raslam+lc --max-scans 400 --out " + out + " --quiet").status, 0);
  }
  const std::string report = testing::ReadText(outs[0] + "/report.json");
  EXPECT_NE(report.find("\"scans\": 400"), std::string::npos) << report;
  EXPECT_EQ(report.find("\"loop_edges\": 0,"), std::string::npos) << "no loop edge kept:\n" << report;
  EXPECT_EQ(report.find("\"graph_optimizations\": 0,"), std::string::npos) << "no optimization:\n" << report;
  for (const char* file : {"trajectory.tum", "graph.g2o", "landmarks.csv", "map.pgm", "map.bt"}) {
    const std::string a = testing::ReadText(outs[0] + "/" + file), b = testing::ReadText(outs[1] + "/" + file);
    EXPECT_FALSE(a.empty()) << file;
    EXPECT_TRUE(a == b) << file << " differs between two runs";
  }
}

}  // namespace
}  // namespace raslam
