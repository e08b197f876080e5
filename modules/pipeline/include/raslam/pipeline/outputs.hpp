#pragma once

#include <string>

#include "raslam/io/staged_outputs.hpp"
#include "raslam/pipeline/runner.hpp"

namespace raslam::pipeline {

/// options.yaml: the configuration a run used, readable by LoadRunOptions (raslam run --config);
/// the mode and the start, which the configuration does not hold, in comments above it.
std::string OptionsYaml(const RunOptions& options);

/// Stages a run's folder in `outputs` (nothing lands before outputs.Commit()):
/// - trajectory.tum (map_from_laser of every frame, TUM) and options.yaml;
/// - with a grid: map.pgm + map.yaml (ROS map_server), map.bt (OctoMap) and map.png (the map,
///   the path, the landmarks and the loop edges); without one, map.png of the path and landmarks;
/// - landmarks.csv with a feature map, graph.g2o with loop closure;
/// - mode localize: map.png alone, of the saved map with this run's path.
void StageRunOutputs(io::StagedOutputs& outputs, const RunSummary& summary, const RunOptions& options);

/// The map an earlier run saved in `directory` (its --out, or Slam::Save's folder): the grid from
/// map.bt (with options.grid's sensor model), and, when `with_landmarks` and the folder has a
/// landmarks.csv, the feature map from it (with options.feature_map). Throws InputError naming
/// the file on a missing or malformed one.
PriorMap ReadSavedMap(const std::string& directory, const RunOptions& options, bool with_landmarks);

}  // namespace raslam::pipeline
