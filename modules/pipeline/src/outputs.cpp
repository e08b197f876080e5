#include "raslam/pipeline/outputs.hpp"

#include <cstdio>
#include <vector>

#include "raslam/grid/map_export.hpp"
#include "raslam/io/atomic_file.hpp"
#include "raslam/io/trajectory_io.hpp"
#include "raslam/loop_closure/g2o_io.hpp"
#include "raslam/pipeline/config.hpp"

namespace raslam::pipeline {
namespace {

/// map.pgm + map.yaml, map.bt and map.png, landmarks.csv and graph.g2o, as the run has them.
void StageMaps(io::StagedOutputs& outputs, const RunSummary& summary) {
  std::vector<grid::PngLandmark> landmarks;
  if (summary.features) {
    outputs.Stage("landmarks.csv",
                  [&](const std::string& path) { ramf::WriteLandmarksCsv(*summary.features, path); });
    for (const ramf::Landmark& l : summary.features->landmarks())
      if (l.confirmed()) landmarks.push_back({l.position, l.radius_meters});
  }
  if (!summary.grid) {  // an input without raw scans has no occupancy map: path and landmarks
    outputs.Stage("map.png", [&](const std::string& path) {
      grid::WriteTrajectoryPng(path, summary.robot_path, landmarks);
    });
    return;
  }
  std::vector<grid::PngSegment> loops;
  if (summary.loop_closer) {
    const loop_closure::LoopCloser& closer = *summary.loop_closer;
    outputs.Stage("graph.g2o", [&](const std::string& path) { loop_closure::WriteG2o(path, closer.graph()); });
    for (const std::size_t e : closer.loop_edges()) {
      const loop_closure::PoseEdge& edge = closer.graph().edges[e];
      loops.push_back({closer.graph().poses[edge.from].translation(), closer.graph().poses[edge.to].translation()});
    }
  }
  const grid::OccupancyGrid& map = *summary.grid;
  grid::WritePgmYaml(map, outputs.Stage("map.pgm"), outputs.Stage("map.yaml"));
  outputs.Stage("map.bt", [&](const std::string& path) { grid::WriteBt(map, path); });
  outputs.Stage("map.png", [&](const std::string& path) {
    grid::WritePng(path, map, summary.robot_path, landmarks, loops);
  });
}

}  // namespace

std::string OptionsYaml(const RunOptions& options) {
  std::string text = "# the options of this run (raslam run --config reads this file)\n# mode: " +
                     ToString(options.mode) + "\n";
  if (options.start_map_from_robot) {
    const Pose2& s = *options.start_map_from_robot;
    char line[128];
    std::snprintf(line, sizeof line, "# start: %.17g,%.17g,%.17g\n", s.x(), s.y(), s.theta());
    text += line;
  }
  return text + ToYaml(options);
}

void StageRunOutputs(io::StagedOutputs& outputs, const RunSummary& summary, const RunOptions& options) {
  outputs.Stage("trajectory.tum", [&](const std::string& path) { io::WriteTum(path, summary.laser_trajectory); });
  outputs.Stage("options.yaml", [&](const std::string& path) { io::WriteFileAtomically(path, OptionsYaml(options)); });
  if (options.mode == Mode::kLocalize && summary.grid) {
    outputs.Stage("map.png", [&](const std::string& path) { grid::WritePng(path, *summary.grid, summary.robot_path); });
  } else {
    StageMaps(outputs, summary);
  }
}

}  // namespace raslam::pipeline
