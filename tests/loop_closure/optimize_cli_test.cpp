// `raslam optimize` run as a user would: exit codes, messages, the written graph.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "raslam/loop_closure/initialization.hpp"
#include "raslam/map_io/g2o.hpp"
#include "synthetic_graph.hpp"
#include "test_support.hpp"

namespace raslam::loop_closure {
namespace {

using Outcome = ::raslam::testing::ProgramOutcome;

Outcome RunTool(const std::string& arguments) { return ::raslam::testing::RunProgram("raslam", arguments); }

std::string NoisyGraphFile() {
  testing::SyntheticOptions synthetic;
  synthetic.translation_stddev_meters = 0.02;
  synthetic.rotation_stddev_radians = 0.01;
  auto world = testing::MakeSquareLaps(synthetic);
  const std::string path = ::raslam::testing::MakeTempDir() + "/in.g2o";
  map_io::WriteG2o(path, world.graph);
  return path;
}

TEST(OptimizeCli, WritesTheOptimisedGraphAndReportsChiSquare) {
  const std::string in = NoisyGraphFile();
  const std::string out = ::raslam::testing::MakeTempDir() + "/out.g2o";
  const Outcome o = RunTool("optimize '" + in + "' --out '" + out + "' --init chain --json");
  ASSERT_EQ(o.status, 0) << o.err;
  for (const char* key : {"\"chi_square_initial\"", "\"chi_square_final\"", "\"iterations\"", "\"wall_seconds\"",
                          "\"converged\": true", "\"initialization\": \"chain\""})
    EXPECT_NE(o.out.find(key), std::string::npos) << key << " in\n" << o.out;
  const map_io::G2oFile written = map_io::ReadG2o(out);
  map_io::G2oFile input = map_io::ReadG2o(in);
  InitializeChain(input.graph);
  EXPECT_LT(ChiSquare(written.graph), ChiSquare(input.graph));
  const OptimizationResult again = Optimize(input.graph);
  EXPECT_NEAR(ChiSquare(written.graph), again.final_chi_square, 1e-6 * again.final_chi_square);
}

/// The number printed after `label` in `text`; NaN when the label is absent.
double NumberAfter(const std::string& text, const std::string& label) {
  const std::size_t at = text.find(label);
  return at == std::string::npos ? std::nan("") : std::strtod(text.c_str() + at + label.size(), nullptr);
}

// The text output's figures are the graph's: χ² of the file's poses (the truth here), of the
// LAGO start and of the written result, each recomputed from the files; a minimum of the robust
// cost is no worse than the truth, and the start no better than the result.
TEST(OptimizeCli, PrintsChiSquareBeforeAndAfter) {
  testing::SyntheticOptions synthetic;
  synthetic.translation_stddev_meters = 0.02;
  synthetic.rotation_stddev_radians = 0.01;
  const testing::SyntheticGraph world = testing::MakeSquareLaps(synthetic);
  const std::string in = ::raslam::testing::MakeTempDir() + "/in.g2o";
  map_io::WriteG2o(in, world.graph);
  const std::string out = ::raslam::testing::MakeTempDir() + "/o.g2o";
  const Outcome o = RunTool("optimize '" + in + "' --out '" + out + "' --kernel huber");
  ASSERT_EQ(o.status, 0) << o.err;
  const map_io::G2oFile file = map_io::ReadG2o(in);
  PoseGraph start = file.graph;
  InitializeLago(start);
  const PoseGraph written = map_io::ReadG2o(out).graph;
  const double at_truth = ChiSquare(file.graph), at_start = ChiSquare(start), at_end = ChiSquare(written);
  const auto near = [](double printed, double expected) { return std::abs(printed - expected) <= 1e-5 * expected; };
  EXPECT_PRED2(near, NumberAfter(o.out, "chi2 of the file's poses  "), at_truth) << o.out;
  EXPECT_PRED2(near, NumberAfter(o.out, "initialisation lago          chi2 "), at_start) << o.out;
  EXPECT_PRED2(near, NumberAfter(o.out, "levenberg-marquardt, kernel huber: chi2 "), at_end) << o.out;
  EXPECT_NE(o.out.find("iterations, converged"), std::string::npos) << o.out;
  const double robust_start = RobustChiSquare(start, RobustKernel::kHuber, 1.0);
  const double robust_end = RobustChiSquare(written, RobustKernel::kHuber, 1.0);
  EXPECT_PRED2(near, NumberAfter(o.out, "robust cost "), robust_start) << o.out;
  EXPECT_PRED2(near, NumberAfter(o.out, " -> "), robust_end) << o.out;
  EXPECT_LE(robust_end, RobustChiSquare(file.graph, RobustKernel::kHuber, 1.0) * (1.0 + 1e-9));
  EXPECT_LE(robust_end, robust_start);
}

TEST(OptimizeCli, MissingOutIsAUsageError) {
  const Outcome o = RunTool("optimize '" + NoisyGraphFile() + "'");
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("--out"), std::string::npos) << o.err;
}

TEST(OptimizeCli, UnknownKernelIsAUsageError) {
  const Outcome o = RunTool("optimize '" + NoisyGraphFile() + "' --out x.g2o --kernel tukey");
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("tukey"), std::string::npos) << o.err;
}

TEST(OptimizeCli, InitFileWithoutVerticesIsAUsageError) {
  const std::string in = ::raslam::testing::WriteText("edges.g2o", "EDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\n");
  const Outcome o = RunTool("optimize '" + in + "' --out '" + ::raslam::testing::MakeTempDir() + "/o.g2o' --init file");
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("no VERTEX_SE2"), std::string::npos) << o.err;
}

TEST(OptimizeCli, MalformedGraphIsAnErrorNamingFileAndLineAndWritesNothing) {
  const std::string in = ::raslam::testing::WriteText("bad.g2o", "VERTEX_SE2 0 0 0 0\nEDGE_SE2 0 1 oops\n");
  const std::string dir = ::raslam::testing::MakeTempDir();
  const Outcome o = RunTool("optimize '" + in + "' --out '" + dir + "/out.g2o'");
  EXPECT_EQ(o.status, 1);
  EXPECT_NE(o.err.find(in + ":2:"), std::string::npos) << o.err;
  EXPECT_TRUE(::raslam::testing::ReadText(dir + "/out.g2o").empty());
}

}  // namespace
}  // namespace raslam::loop_closure
