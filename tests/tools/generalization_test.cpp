// Issue 15: one short simulated world per class — an office corridor loop, a park driven without
// odometry, a campus — made by `raslam simulate` and run by `raslam run` as a user would, each
// held to its measured relation error plus 10 %. The worlds are smaller than bench/generalize's
// (whose figures are in BENCHMARKS.md) so that the suite stays short; the office's also shows
// that its corridor is right only with the corridor fixes on.
//
// Under RASLAM_TEST_SCAN_LIMIT (the sanitizer run) the runs read that many scans and the errors
// are not checked.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "raslam/eval/relation_metric.hpp"
#include "raslam/io/trajectory_io.hpp"
#include "test_support.hpp"

namespace raslam {
namespace {

struct World {
  const char* name;
  const char* simulate;    ///< raslam simulate flags (world, size, robot, laser)
  const char* run;         ///< raslam run flags (mode, odometry)
  double measured_meters;  ///< mean translational relation error when this test was written
  double min_loop_edges;
};

const char* ScanLimit() {
  const char* limit = std::getenv("RASLAM_TEST_SCAN_LIMIT");
  return limit != nullptr && *limit != '\0' ? limit : nullptr;
}

struct Outcome {
  double translation_mean_meters = 0.0;
  double translation_max_meters = 0.0;
  double loop_edges = 0.0;
};

Outcome SimulateAndRun(const World& world, const std::string& extra = "") {
  const std::string dir = testing::MakeTempDir();
  const testing::ProgramOutcome simulated =
      testing::RunProgram("raslam", std::string("simulate ") + world.simulate + " --out " + dir + "/sim");
  EXPECT_EQ(simulated.status, 0) << simulated.err;
  std::string run = std::string("run ") + dir + "/sim/log.clf --out " + dir + "/run --quiet " + world.run + extra;
  if (const char* limit = ScanLimit()) run += std::string(" --max-scans ") + limit;
  const testing::ProgramOutcome ran = testing::RunProgram("raslam", run);
  EXPECT_EQ(ran.status, 0) << ran.err;
  Outcome outcome;
  if (simulated.status != 0 || ran.status != 0) return outcome;
  const eval::RelationErrors errors =
      eval::EvaluateRelations(io::ReadRelations(dir + "/sim/relations.txt"), io::ReadTum(dir + "/run/trajectory.tum"));
  outcome.translation_mean_meters = errors.translation_meters.mean;
  outcome.translation_max_meters = errors.translation_max_meters;
  outcome.loop_edges = testing::JsonNumber(testing::ReadText(dir + "/run/report.json"), "loop_edges");
  std::printf("[ measured ] %s: relation error %.4f m (median %.4f, max %.3f), %.0f loop edges%s\n", world.name,
              errors.translation_meters.mean, errors.translation_median_meters, errors.translation_max_meters,
              outcome.loop_edges, extra.c_str());
  return outcome;
}

class Generalization : public ::testing::TestWithParam<World> {};

TEST_P(Generalization, StaysWithinItsMeasuredError) {
  const World& world = GetParam();
  const Outcome outcome = SimulateAndRun(world);
  if (ScanLimit()) GTEST_SKIP() << "RASLAM_TEST_SCAN_LIMIT is set: a cut run, errors not checked";
  EXPECT_LE(outcome.translation_mean_meters, 1.1 * world.measured_meters) << world.name;
  EXPECT_GE(outcome.loop_edges, world.min_loop_edges) << world.name;
}

// A 45 x 40 m floor: corridor loops, rooms entered by one door and left by another, a bare
// corridor, driven twice (the second lap the other way round) by a robot whose odometry is 1 %
// long, turns 1 % short and drifts 0.5 deg/m.
const World kOffice{"office corridor loop",
                    "--world office --seed 11 --width-m 45 --height-m 40 --beams 180 --range-m 30 --rate-hz 5 "
                    "--speed-mps 1.0 --translation-scale 0.01 --rotation-scale -0.01 --drift-deg-per-m 0.5",
                    "--mode raslam+lc", 0.00873, 50};
// A 60 x 60 m park (trees give about half of the returns), without odometry: the paper's case.
const World kPark{"park without odometry",
                  "--world park --seed 11 --width-m 60 --height-m 60 --beams 180 --range-m 30 --rate-hz 10 "
                  "--speed-mps 1.0",
                  "--mode raslam+lc --no-odometry", 0.00504, 15};
// A 70 x 60 m campus: buildings with ring corridors, a yard with trees; 361 beams, 80 m.
const World kCampus{"campus",
                    "--world campus --seed 11 --width-m 70 --height-m 60 --beams 361 --range-m 80 --rate-hz 5 "
                    "--speed-mps 1.2 --translation-scale -0.015 --drift-deg-per-m -0.5",
                    "--mode raslam+lc", 0.00517, 60};

INSTANTIATE_TEST_SUITE_P(OneWorldPerClass, Generalization, ::testing::Values(kOffice, kPark, kCampus),
                         [](const ::testing::TestParamInfo<World>& info) {
                           return std::string(info.index == 0   ? "Office"
                                              : info.index == 1 ? "ParkWithoutOdometry"
                                                                : "Campus");
                         });

// The office with the corridor fixes off (the scan match's degenerate axis not held, loop edges
// along a corridor trusted along its axis): the defaults before issue 15.
TEST(Generalization, TheOfficeNeedsTheCorridorFixes) {
  if (ScanLimit()) GTEST_SKIP() << "RASLAM_TEST_SCAN_LIMIT is set: a cut run, errors not checked";
  const std::string config =
      testing::WriteText("corridor_fixes_off.yaml",
                         "scan_match:\n  hold_degenerate_axis: false\n  degenerate_anisotropy: 0\n"
                         "loop_closure:\n  max_match_anisotropy: 0\n");
  const Outcome with = SimulateAndRun(kOffice);
  const Outcome without = SimulateAndRun(kOffice, " --config " + config);
  EXPECT_GT(without.translation_mean_meters, 2.0 * with.translation_mean_meters);
}

// A campus driven without odometry (361 beams, 80 m, 10 Hz, 1 m/s, people walking), to 300 s: at
// 274 s the ICP's coarse gate carried the scan 0.8 m forward in one frame, onto a structure beside
// the true pose, and back 0.8 s later (relations 1 s long then off by up to 1.6 m). Checked against
// the constant-velocity prediction (scan_match.prediction_disagreement_chi2), such a match is
// matched again from the prediction with the fine gate alone. Measured when written: largest
// relation error 0.34 m with the check, 1.63 m without.
TEST(Generalization, TheCampusWithoutOdometryNeedsThePredictionCheck) {
  if (ScanLimit()) GTEST_SKIP() << "RASLAM_TEST_SCAN_LIMIT is set: a cut run, errors not checked";
  const World campus{"campus without odometry, to 300 s",
                     "--world campus --seed 2 --width-m 80 --height-m 70 --beams 361 --range-m 80 --rate-hz 10 "
                     "--speed-mps 1.0 --drift-deg-per-m 1.0 --walkers 5",
                     "--mode icp+grid --no-odometry --max-scans 2000", 0.0, 0};
  const std::string config =
      testing::WriteText("prediction_check_off.yaml", "scan_match:\n  prediction_disagreement_chi2: 0\n");
  const Outcome with = SimulateAndRun(campus);
  const Outcome without = SimulateAndRun(campus, " --config " + config);
  EXPECT_LT(with.translation_max_meters, 0.5);
  EXPECT_GT(without.translation_max_meters, 1.0);
}

}  // namespace
}  // namespace raslam
