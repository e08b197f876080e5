// The five 2D pose-graph benchmarks of ../shared/data/posegraphs (see its README.md): optimised from
// the default LAGO start they must reach the README's reference χ² within 0.1 %.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "raslam/loop_closure/initialization.hpp"
#include "raslam/loop_closure/pose_graph.hpp"
#include "raslam/map_io/g2o.hpp"
#include "test_support.hpp"

namespace raslam::loop_closure {
namespace {

struct Benchmark {
  const char* file;
  std::size_t poses;
  std::size_t edges;
  double reference_chi_square;
};

void PrintTo(const Benchmark& b, std::ostream* os) { *os << b.file; }

class PoseGraphBenchmark : public ::testing::TestWithParam<Benchmark> {};

TEST_P(PoseGraphBenchmark, ReachesTheReferenceChiSquareFromTheLagoStart) {
  const Benchmark& b = GetParam();
  std::string path;
  RASLAM_REQUIRE_DATA(std::string("posegraphs/") + b.file, path);
  map_io::G2oFile file = map_io::ReadG2o(path);
  EXPECT_EQ(file.graph.size(), b.poses);
  EXPECT_EQ(file.graph.edges.size(), b.edges);
  InitializeLago(file.graph);
  for (const Algorithm algorithm : {Algorithm::kLevenbergMarquardt, Algorithm::kGaussNewton}) {
    PoseGraph graph = file.graph;
    OptimizerOptions options;
    options.algorithm = algorithm;
    const OptimizationResult result = Optimize(graph, options);
    EXPECT_TRUE(result.converged);
    EXPECT_NEAR(result.final_chi_square, b.reference_chi_square, 1e-3 * b.reference_chi_square)
        << b.file << (algorithm == Algorithm::kGaussNewton ? " gauss-newton" : " levenberg-marquardt");
    EXPECT_DOUBLE_EQ(result.final_chi_square, ChiSquare(graph));
  }
}

INSTANTIATE_TEST_SUITE_P(SeSync, PoseGraphBenchmark,
                         ::testing::Values(Benchmark{"intel.g2o", 1728, 2512, 45.0047},
                                           Benchmark{"MIT.g2o", 808, 827, 41.1633},
                                           Benchmark{"CSAIL.g2o", 1045, 1172, 40.5551},
                                           Benchmark{"manhattan.g2o", 3500, 5453, 3549.04},
                                           Benchmark{"city10000.g2o.gz", 10000, 20687, 511.985}),
                         [](const ::testing::TestParamInfo<Benchmark>& info) {
                           std::string name = info.param.file;
                           return name.substr(0, name.find('.'));
                         });

// Why LAGO is the default: MIT's odometry (the file's poses) has drifted so far in heading that the
// loop edges start with rotation errors wrapped past ±π, and the optimizer settles in a local
// minimum (the README's χ² ≈ 771).
TEST(PoseGraphBenchmarkMit, FromTheFilePosesStallsInALocalMinimum) {
  std::string path;
  RASLAM_REQUIRE_DATA("posegraphs/MIT.g2o", path);
  map_io::G2oFile file = map_io::ReadG2o(path);
  ASSERT_TRUE(file.has_vertices);
  const OptimizationResult result = Optimize(file.graph);
  EXPECT_GT(result.final_chi_square, 10.0 * 41.1633);
}

}  // namespace
}  // namespace raslam::loop_closure
