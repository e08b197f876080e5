#include "raslam/map_io/g2o.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <string_view>
#include <unordered_map>
#include <vector>

#include <Eigen/Cholesky>

#include "raslam/core/errors.hpp"
#include "raslam/io/atomic_file.hpp"
#include "raslam/io/line_reader.hpp"

namespace raslam::map_io {

using loop_closure::PoseEdge;
using loop_closure::PoseGraph;

namespace {

constexpr std::size_t kMaxLineBytes = 4096;

bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

std::vector<std::string_view> Fields(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && IsSpace(line[i])) ++i;
    const std::size_t begin = i;
    while (i < line.size() && !IsSpace(line[i])) ++i;
    if (i > begin) fields.push_back(line.substr(begin, i - begin));
  }
  return fields;
}

// A record's numbers, with errors that say which field of which line.
class LineParser {
 public:
  LineParser(const io::LineReader& reader, const std::vector<std::string_view>& fields)
      : reader_(reader), fields_(fields) {}

  [[noreturn]] void Fail(const std::string& message) const {
    throw InputError(reader_.path(), reader_.line_number(), message);
  }
  void ExpectCount(std::size_t numbers, const char* layout) const {
    if (fields_.size() != numbers + 1)
      Fail(std::string(fields_[0]) + " needs " + std::to_string(numbers) + " fields (" + layout + "), found " +
           std::to_string(fields_.size() - 1));
  }
  long Id(std::size_t field) const {
    const std::string_view text = fields_[field];
    long value = 0;
    const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (error != std::errc() || end != text.data() + text.size())
      Fail("field " + std::to_string(field) + " '" + std::string(text) + "' is not an integer vertex id");
    return value;
  }
  double Number(std::size_t field) const {
    const std::string_view text = fields_[field];
    double value = 0.0;
    const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (error != std::errc() || end != text.data() + text.size() || !std::isfinite(value))
      Fail("field " + std::to_string(field) + " '" + std::string(text) + "' is not a finite number");
    return value;
  }

 private:
  const io::LineReader& reader_;
  const std::vector<std::string_view>& fields_;
};

struct RawEdge {
  long from_id = 0;
  long to_id = 0;
  Pose2 measurement;
  Eigen::Matrix3d information;
  std::size_t line = 0;
};

void AppendNumber(std::string* out, double value) {
  char text[32];
  std::snprintf(text, sizeof text, " %.17g", value);
  *out += text;
}

}  // namespace

G2oFile ReadG2o(const std::string& path) {
  io::LineReader reader(path, kMaxLineBytes);
  G2oFile file;
  PoseGraph& graph = file.graph;
  std::unordered_map<long, std::size_t> index_of;
  std::vector<RawEdge> edges;
  long fixed_id = 0;
  std::size_t fixed_line = 0;
  while (reader.ReadLine()) {
    const std::vector<std::string_view> fields = Fields(reader.line());
    if (fields.empty() || fields[0][0] == '#') continue;
    const LineParser parse(reader, fields);
    const std::string_view tag = fields[0];
    if (tag == "VERTEX_SE2") {
      parse.ExpectCount(4, "id x y theta");
      const long id = parse.Id(1);
      const Pose2 pose(parse.Number(2), parse.Number(3), parse.Number(4));
      if (!index_of.emplace(id, graph.size()).second) parse.Fail("duplicate VERTEX_SE2 id " + std::to_string(id));
      graph.AddVertex(id, pose);
    } else if (tag == "EDGE_SE2") {
      parse.ExpectCount(11, "i j dx dy dtheta I11 I12 I13 I22 I23 I33");
      RawEdge edge;
      edge.from_id = parse.Id(1);
      edge.to_id = parse.Id(2);
      if (edge.from_id == edge.to_id) parse.Fail("EDGE_SE2 from vertex " + std::to_string(edge.from_id) + " to itself");
      edge.measurement = Pose2(parse.Number(3), parse.Number(4), parse.Number(5));
      Eigen::Matrix3d& info = edge.information;
      info(0, 0) = parse.Number(6);
      info(0, 1) = info(1, 0) = parse.Number(7);
      info(0, 2) = info(2, 0) = parse.Number(8);
      info(1, 1) = parse.Number(9);
      info(1, 2) = info(2, 1) = parse.Number(10);
      info(2, 2) = parse.Number(11);
      if (Eigen::LLT<Eigen::Matrix3d>(info).info() != Eigen::Success)
        parse.Fail("EDGE_SE2 information matrix is not positive definite");
      edge.line = reader.line_number();
      edges.push_back(edge);
    } else if (tag == "FIX") {
      parse.ExpectCount(1, "id");
      if (fixed_line != 0) parse.Fail("a second FIX line (one fixed vertex is supported)");
      fixed_id = parse.Id(1);
      fixed_line = reader.line_number();
    } else {
      parse.Fail("unsupported record '" + std::string(tag) + "' (VERTEX_SE2, EDGE_SE2 and FIX are read)");
    }
  }
  if (graph.size() == 0 && edges.empty()) throw InputError(path, 0, "no VERTEX_SE2 or EDGE_SE2 line");

  file.has_vertices = graph.size() > 0;
  if (!file.has_vertices) {
    std::vector<long> ids;
    for (const RawEdge& edge : edges) {
      ids.push_back(edge.from_id);
      ids.push_back(edge.to_id);
    }
    std::sort(ids.begin(), ids.end());
    ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
    for (long id : ids) index_of.emplace(id, graph.AddVertex(id, Pose2()));
  }
  auto index = [&](long id, std::size_t line, const char* record) {
    const auto it = index_of.find(id);
    if (it == index_of.end())
      throw InputError(
          path, line,
          std::string(record) + " names vertex id " + std::to_string(id) + ", which has no VERTEX_SE2 line");
    return it->second;
  };
  graph.edges.reserve(edges.size());
  for (const RawEdge& edge : edges) {
    graph.AddEdge(index(edge.from_id, edge.line, "EDGE_SE2"), index(edge.to_id, edge.line, "EDGE_SE2"),
                  edge.measurement, edge.information);
  }
  graph.fixed_vertex = fixed_line != 0 ? index(fixed_id, fixed_line, "FIX") : 0;
  return file;
}

void WriteG2o(const std::string& path, const PoseGraph& graph) {
  std::string out;
  out.reserve(64 * graph.size() + 160 * graph.edges.size());
  if (graph.fixed_vertex != 0 && graph.fixed_vertex < graph.size())
    out += "FIX " + std::to_string(graph.ids[graph.fixed_vertex]) + "\n";
  for (std::size_t v = 0; v < graph.size(); ++v) {
    out += "VERTEX_SE2 " + std::to_string(graph.ids[v]);
    AppendNumber(&out, graph.poses[v].x());
    AppendNumber(&out, graph.poses[v].y());
    AppendNumber(&out, graph.poses[v].theta());
    out += '\n';
  }
  for (const PoseEdge& edge : graph.edges) {
    out += "EDGE_SE2 " + std::to_string(graph.ids[edge.from]) + " " + std::to_string(graph.ids[edge.to]);
    AppendNumber(&out, edge.measurement.x());
    AppendNumber(&out, edge.measurement.y());
    AppendNumber(&out, edge.measurement.theta());
    const Eigen::Matrix3d& info = edge.information;
    for (const double value : {info(0, 0), info(0, 1), info(0, 2), info(1, 1), info(1, 2), info(2, 2)})
      AppendNumber(&out, value);
    out += '\n';
  }
  io::WriteFileAtomically(path, out);
}

}  // namespace raslam::map_io
