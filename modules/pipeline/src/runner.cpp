#include "raslam/pipeline/runner.hpp"

#include <chrono>
#include <stdexcept>

namespace raslam::pipeline {

Mode ParseMode(const std::string& name) {
  if (name == "icp") return Mode::kIcp;
  throw std::invalid_argument("unknown mode '" + name + "' (this build offers: icp)");
}

std::string ToString(Mode mode) {
  switch (mode) {
    case Mode::kIcp:
      return "icp";
  }
  return "unknown";
}

Pipeline MakePipeline(const RunOptions& options) {
  auto submap = std::make_shared<registration::LocalSubmap>(options.submap);
  Pipeline pipeline;
  pipeline.Add(std::make_unique<PreprocessStage>(options.preprocess))
      .Add(std::make_unique<OdometryStage>(options.odometry_noise))
      .Add(std::make_unique<ScanMatchStage>(options.scan_match, submap))
      .Add(std::make_unique<SubmapUpdateStage>(submap));
  return pipeline;
}

RunSummary Run(FrameSource& source, const RunOptions& options, const Progress& progress) {
  Pipeline pipeline = MakePipeline(options);
  RunSummary summary;
  const auto start = std::chrono::steady_clock::now();
  Frame frame;
  std::optional<PoseGaussian> previous_pose;
  double previous_time = 0.0, first_time = 0.0;
  while (source.Next(frame)) {
    frame.previous_map_from_robot = previous_pose;
    frame.previous_time_seconds = previous_time;
    pipeline.Process(frame);

    if (summary.frames == 0) first_time = frame.time_seconds;
    ++summary.frames;
    if (frame.odom_from_robot) ++summary.frames_with_odometry;
    if (frame.motion_source == MotionSource::kPrediction) ++summary.failed_matches;
    summary.log_duration_seconds = frame.time_seconds - first_time;
    summary.laser_trajectory.push_back({frame.timestamp, frame.time_seconds, frame.map_from_laser()});
    previous_pose = frame.map_from_robot;
    previous_time = frame.time_seconds;
    summary.wall_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (progress) progress(frame, summary);
  }
  summary.timings = pipeline.Timings();
  return summary;
}

}  // namespace raslam::pipeline
