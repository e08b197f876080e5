#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "raslam/core/stage.hpp"
#include "raslam/core/trajectory.hpp"
#include "raslam/pipeline/stages.hpp"

namespace raslam::pipeline {

/// The tool's modes (DESIGN: the paper's four conditions). This build offers `icp`.
enum class Mode { kIcp };

/// "icp" → Mode::kIcp; throws std::invalid_argument naming the unknown mode.
Mode ParseMode(const std::string& name);
std::string ToString(Mode mode);

/// Everything a run is configured by. Every default lives in the component option structs.
struct RunOptions {
  Mode mode = Mode::kIcp;
  PreprocessOptions preprocess;
  registration::OdometryNoiseOptions odometry_noise;
  ScanMatchOptions scan_match;
  registration::LocalSubmapOptions submap;
};

/// The stages of `options.mode`, in order. Throws std::invalid_argument on invalid options.
Pipeline MakePipeline(const RunOptions& options);

struct RunSummary {
  std::size_t frames = 0;
  std::size_t failed_matches = 0;      ///< frames where the prediction stood in for the match
  std::size_t frames_with_odometry = 0;
  double log_duration_seconds = 0.0;   ///< last minus first timestamp
  double wall_seconds = 0.0;
  Trajectory laser_trajectory;         ///< map_from_laser of every frame, stamped as the input
  std::vector<StageTiming> timings;
};

/// Called after every frame with the frame just finished and the summary so far.
using Progress = std::function<void(const Frame&, const RunSummary&)>;

/// Runs the pipeline of `options.mode` over every frame of `source`. Throws what the source
/// throws (InputError) and std::invalid_argument for invalid options.
RunSummary Run(FrameSource& source, const RunOptions& options, const Progress& progress = {});

}  // namespace raslam::pipeline
