#include "raslam/pipeline/outputs.hpp"

#include <cstdio>
#include <filesystem>
#include <vector>

#include "raslam/io/atomic_file.hpp"
#include "raslam/io/trajectory_io.hpp"
#include "raslam/map_io/g2o.hpp"
#include "raslam/map_io/landmarks_csv.hpp"
#include "raslam/map_io/map_png.hpp"
#include "raslam/map_io/map_server.hpp"
#include "raslam/map_io/octomap_bt.hpp"
#include "raslam/pipeline/config.hpp"

namespace raslam::pipeline {
namespace {

/// map.pgm + map.yaml, map.bt and map.png, landmarks.csv and graph.g2o, as the run has them.
void StageMaps(io::StagedOutputs& outputs, const RunSummary& summary) {
  std::vector<map_io::PngLandmark> landmarks;
  if (summary.features) {
    outputs.Stage("landmarks.csv",
                  [&](const std::string& path) { map_io::WriteLandmarksCsv(*summary.features, path); });
    for (const ramf::Landmark& l : summary.features->landmarks())
      if (l.confirmed()) landmarks.push_back({l.position, l.radius_meters});
  }
  if (!summary.grid) {  // an input without raw scans has no occupancy map: path and landmarks
    outputs.Stage("map.png",
                  [&](const std::string& path) { map_io::WriteTrajectoryPng(path, summary.robot_path, landmarks); });
    return;
  }
  std::vector<map_io::PngSegment> loops;
  if (summary.loop_closer) {
    const loop_closure::LoopCloser& closer = *summary.loop_closer;
    outputs.Stage("graph.g2o", [&](const std::string& path) { map_io::WriteG2o(path, closer.graph()); });
    for (const std::size_t e : closer.loop_edges()) {
      const loop_closure::PoseEdge& edge = closer.graph().edges[e];
      loops.push_back({closer.graph().poses[edge.from].translation(), closer.graph().poses[edge.to].translation()});
    }
  }
  const grid::OccupancyGrid& map = *summary.grid;
  map_io::WritePgmYaml(map, outputs.Stage("map.pgm"), outputs.Stage("map.yaml"));
  // The picture first: the tree map.bt builds is freed after it, but its many small nodes may
  // stay in the heap and add to the picture's buffers.
  outputs.Stage("map.png",
                [&](const std::string& path) { map_io::WritePng(path, map, summary.robot_path, landmarks, loops); });
  outputs.Stage("map.bt", [&](const std::string& path) { map_io::WriteBt(map, path); });
}

}  // namespace

std::string OptionsYaml(const RunOptions& options) {
  std::string text =
      "# the options of this run (raslam run --config reads this file)\n# mode: " + ToString(options.mode) + "\n";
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
    outputs.Stage("map.png",
                  [&](const std::string& path) { map_io::WritePng(path, *summary.grid, summary.robot_path); });
  } else {
    StageMaps(outputs, summary);
  }
}

PriorMap ReadSavedMap(const std::string& directory, const RunOptions& options, bool with_landmarks) {
  const std::filesystem::path dir(directory);
  PriorMap map;
  map.grid = std::make_shared<grid::OccupancyGrid>(map_io::ReadBt((dir / "map.bt").string(), options.grid));
  const std::string landmarks = (dir / "landmarks.csv").string();
  if (with_landmarks && std::filesystem::exists(landmarks)) {
    map.features = std::make_shared<ramf::FeatureMap>(options.feature_map);
    for (const ramf::Landmark& l : map_io::ReadLandmarksCsv(landmarks)) map.features->AddSaved(l);
  }
  return map;
}

}  // namespace raslam::pipeline
