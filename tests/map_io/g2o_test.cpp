#include "raslam/map_io/g2o.hpp"

#include <gtest/gtest.h>
#include <zlib.h>

#include <string>

#include "raslam/core/errors.hpp"
#include "synthetic_graph.hpp"
#include "test_support.hpp"

namespace raslam::map_io {
namespace {

using loop_closure::PoseEdge;
using loop_closure::PoseGraph;
using ::raslam::testing::MakeTempDir;
using ::raslam::testing::WriteText;

const char* const kTwoPoses =
    "VERTEX_SE2 0 0 0 0\n"
    "VERTEX_SE2 1 1 0 0.5\n"
    "EDGE_SE2 0 1 1 0 0.5 100 0 0 100 0 400\n";

void ExpectSameGraph(const PoseGraph& expected, const PoseGraph& actual) {
  ASSERT_EQ(expected.size(), actual.size());
  ASSERT_EQ(expected.edges.size(), actual.edges.size());
  EXPECT_EQ(expected.ids, actual.ids);
  EXPECT_EQ(expected.fixed_vertex, actual.fixed_vertex);
  for (std::size_t v = 0; v < expected.size(); ++v) {
    EXPECT_EQ(expected.poses[v].vector(), actual.poses[v].vector()) << "vertex " << v;
  }
  for (std::size_t k = 0; k < expected.edges.size(); ++k) {
    const PoseEdge& a = expected.edges[k];
    const PoseEdge& b = actual.edges[k];
    EXPECT_EQ(a.from, b.from);
    EXPECT_EQ(a.to, b.to);
    EXPECT_EQ(a.measurement.vector(), b.measurement.vector()) << "edge " << k;
    EXPECT_EQ(a.information, b.information) << "edge " << k;
  }
}

TEST(G2o, WriteThenReadGivesTheSameGraph) {
  loop_closure::testing::SyntheticOptions synthetic;
  synthetic.translation_stddev_meters = 0.03;
  synthetic.rotation_stddev_radians = 0.02;
  auto world = loop_closure::testing::MakeSquareLaps(synthetic);
  world.graph.edges[3].information(0, 1) = world.graph.edges[3].information(1, 0) = 12.345678901234567;
  world.graph.edges[3].information(1, 2) = world.graph.edges[3].information(2, 1) = -0.1;
  world.graph.fixed_vertex = 4;  // written as a FIX line
  const std::string path = MakeTempDir() + "/graph.g2o";
  WriteG2o(path, world.graph);
  const G2oFile file = ReadG2o(path);
  EXPECT_TRUE(file.has_vertices);
  ExpectSameGraph(world.graph, file.graph);
}

TEST(G2o, ReadsGzipAndThePlainFileAlike) {
  const std::string plain = WriteText("two.g2o", kTwoPoses);
  const std::string gz = MakeTempDir() + "/two.g2o.gz";
  gzFile out = gzopen(gz.c_str(), "wb");
  ASSERT_NE(out, nullptr);
  gzputs(out, kTwoPoses);
  gzclose(out);
  const G2oFile a = ReadG2o(plain);
  const G2oFile b = ReadG2o(gz);
  ExpectSameGraph(a.graph, b.graph);
  ASSERT_EQ(a.graph.edges.size(), 1u);
  EXPECT_EQ(a.graph.edges[0].information(2, 2), 400.0);
  EXPECT_DOUBLE_EQ(a.graph.poses[1].theta(), 0.5);
}

TEST(G2o, WithoutVerticesMakesOneVertexPerIdInAscendingOrder) {
  const std::string path = WriteText("edges.g2o",
                                     "# only edges\n"
                                     "EDGE_SE2 7 3 1 0 0 1 0 0 1 0 1\n"
                                     "\n"
                                     "EDGE_SE2 3 5 1 0 0 1 0.5 0 1 0 1\n");
  const G2oFile file = ReadG2o(path);
  EXPECT_FALSE(file.has_vertices);
  EXPECT_EQ(file.graph.ids, (std::vector<long>{3, 5, 7}));
  ASSERT_EQ(file.graph.edges.size(), 2u);
  EXPECT_EQ(file.graph.edges[0].from, 2u);
  EXPECT_EQ(file.graph.edges[0].to, 0u);
  EXPECT_EQ(file.graph.edges[1].information(1, 0), 0.5);
  EXPECT_EQ(file.graph.fixed_vertex, 0u);
}

struct Malformed {
  const char* name;
  const char* text;
  std::size_t line;
  const char* says;
};

void PrintTo(const Malformed& c, std::ostream* os) { *os << c.name; }

class G2oMalformed : public ::testing::TestWithParam<Malformed> {};

TEST_P(G2oMalformed, IsAnInputErrorNamingTheFileAndLine) {
  const Malformed& c = GetParam();
  const std::string path = WriteText("bad.g2o", c.text);
  try {
    ReadG2o(path);
    FAIL() << c.name << ": no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_EQ(e.line(), c.line) << e.what();
    EXPECT_NE(std::string(e.what()).find(c.says), std::string::npos) << e.what();
    if (c.line > 0) {
      EXPECT_NE(std::string(e.what()).find(path + ":" + std::to_string(c.line)), std::string::npos);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(
    Cases, G2oMalformed,
    ::testing::Values(
        Malformed{"too_few_fields", "VERTEX_SE2 0 0 0 0\nEDGE_SE2 0 1 1 0 0 1 0 0 1 0\n", 2, "needs 11 fields"},
        Malformed{"not_a_number", "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 0 abc 0\n", 2, "'abc' is not a finite number"},
        Malformed{"nan", "VERTEX_SE2 0 0 nan 0\n", 1, "not a finite number"},
        Malformed{"bad_id", "VERTEX_SE2 1.5 0 0 0\n", 1, "not an integer vertex id"},
        Malformed{"self_edge", "EDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\nEDGE_SE2 2 2 1 0 0 1 0 0 1 0 1\n", 2, "to itself"},
        Malformed{"not_positive_definite", "\n\nEDGE_SE2 0 1 1 0 0 1 0 0 1 0 -1\n", 3, "not positive definite"},
        Malformed{"unknown_record", "VERTEX_SE2 0 0 0 0\nVERTEX_XY 1 2 3\n", 2, "unsupported record 'VERTEX_XY'"},
        Malformed{"duplicate_vertex", "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 0 1 0 0\n", 2, "duplicate VERTEX_SE2 id 0"},
        Malformed{"edge_without_vertex", "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 0 0 0\nEDGE_SE2 0 9 1 0 0 1 0 0 1 0 1\n", 3,
                  "vertex id 9"},
        Malformed{"second_fix", "FIX 0\nFIX 1\n", 2, "second FIX"},
        Malformed{"empty", "# nothing\n\n", 0, "no VERTEX_SE2 or EDGE_SE2"}),
    [](const ::testing::TestParamInfo<Malformed>& info) { return std::string(info.param.name); });

TEST(G2o, MissingFileIsAnInputError) { EXPECT_THROW(ReadG2o(MakeTempDir() + "/absent.g2o"), InputError); }

TEST(G2o, WriteIntoAMissingDirectoryIsAnOutputError) {
  PoseGraph graph;
  graph.AddVertex(0, Pose2());
  EXPECT_THROW(WriteG2o(MakeTempDir() + "/no/such/dir/out.g2o", graph), OutputError);
}

}  // namespace
}  // namespace raslam::map_io
