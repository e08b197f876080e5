// libFuzzer harness: the input is a g2o pose graph (plain text or gzip) read by
// map_io::ReadG2o. A graph that reads is written back with WriteG2o, which promises the
// same doubles, and read again: the same ids, poses, edges, information and fixed vertex, or the
// harness aborts. InputError is the parser's answer to bad input; anything else escaping, a crash
// or a sanitizer report is a finding.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "fuzz_input.hpp"
#include "raslam/core/errors.hpp"
#include "raslam/map_io/g2o.hpp"

namespace {

bool SamePose(const raslam::Pose2& a, const raslam::Pose2& b) {
  return a.x() == b.x() && a.y() == b.y() && a.theta() == b.theta();
}

bool SameGraph(const raslam::loop_closure::PoseGraph& a, const raslam::loop_closure::PoseGraph& b) {
  if (a.ids != b.ids || a.fixed_vertex != b.fixed_vertex || a.edges.size() != b.edges.size()) return false;
  for (std::size_t v = 0; v < a.size(); ++v) {
    if (!SamePose(a.poses[v], b.poses[v])) return false;
  }
  for (std::size_t e = 0; e < a.edges.size(); ++e) {
    const raslam::loop_closure::PoseEdge& x = a.edges[e];
    const raslam::loop_closure::PoseEdge& y = b.edges[e];
    if (x.from != y.from || x.to != y.to || !SamePose(x.measurement, y.measurement) || x.information != y.information)
      return false;
  }
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = raslam::fuzz::ScratchFolder() + "/graph.g2o";
  static const std::string copy = raslam::fuzz::ScratchFolder() + "/copy.g2o";
  raslam::fuzz::WriteBytes(path, std::string_view(reinterpret_cast<const char*>(data), size));
  raslam::map_io::G2oFile file;
  try {
    file = raslam::map_io::ReadG2o(path);
  } catch (const raslam::InputError&) {
    return 0;
  }
  raslam::map_io::WriteG2o(copy, file.graph);
  const raslam::map_io::G2oFile again = raslam::map_io::ReadG2o(copy);
  if (!again.has_vertices || !SameGraph(file.graph, again.graph)) std::abort();
  return 0;
}
