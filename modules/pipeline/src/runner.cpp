#include "raslam/pipeline/runner.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <numeric>
#include <stdexcept>

#include "raslam/pipeline/slam.hpp"

namespace raslam::pipeline {

Mode ParseMode(const std::string& name) {
  if (name == "icp") return Mode::kIcp;
  if (name == "icp+grid") return Mode::kIcpGrid;
  if (name == "raslam") return Mode::kRaslam;
  if (name == "raslam+lc") return Mode::kRaslamLc;
  if (name == "localize") return Mode::kLocalize;
  throw std::invalid_argument("unknown mode '" + name + "' (modes: icp, icp+grid, raslam, raslam+lc, localize)");
}

std::string ToString(Mode mode) {
  switch (mode) {
    case Mode::kIcp:
      return "icp";
    case Mode::kIcpGrid:
      return "icp+grid";
    case Mode::kRaslam:
      return "raslam";
    case Mode::kRaslamLc:
      return "raslam+lc";
    case Mode::kLocalize:
      return "localize";
  }
  return "unknown";
}

namespace {

/// Moves the plugins' stages for `point` to the end of `pipeline`.
void AddStagesAt(StagePoint point, Plugins* plugins, Pipeline& pipeline) {
  if (plugins == nullptr) return;
  for (auto& [at, stage] : plugins->stages)
    if (at == point && stage) pipeline.Add(std::move(stage));
}

std::vector<std::shared_ptr<const gpf::LikelihoodTerm>> TermsOf(Plugins* plugins) {
  return plugins ? std::move(plugins->likelihood_terms) : std::vector<std::shared_ptr<const gpf::LikelihoodTerm>>{};
}

/// Mode localize: registration and the particle filter on the saved grid, which no stage changes.
ModePipeline MakeLocalizePipeline(const RunOptions& options, const PriorMap* map, Plugins* plugins) {
  if (map == nullptr || !map->grid)
    throw std::invalid_argument("mode localize needs a saved map with an occupancy grid");
  auto submap = std::make_shared<registration::LocalSubmap>(options.submap);
  ScanMatchOptions scan_match = options.scan_match;
  scan_match.match_with_odometry = options.localize.match_scans_with_odometry;
  ModePipeline mode;
  mode.tracker = std::make_shared<relocalization::MapTracker>(map->grid, submap, options.relocalization,
                                                              options.start_map_from_robot);
  Pipeline& pipeline = mode.pipeline;
  pipeline.Add(std::make_unique<PreprocessStage>(options.preprocess));
  AddStagesAt(StagePoint::kAfterPreprocessing, plugins, pipeline);
  pipeline.Add(std::make_unique<MotionStage>(scan_match, options.odometry_noise, options.odometry_gate, submap))
      .Add(std::make_unique<GpfStage>(
          std::make_shared<gpf::Localizer>(map->grid, nullptr, options.localization, TermsOf(plugins))))
      .Add(std::make_unique<RelocalizationStage>(mode.tracker));
  AddStagesAt(StagePoint::kAfterLocalization, plugins, pipeline);
  pipeline.Add(std::make_unique<SubmapUpdateStage>(submap));
  AddStagesAt(StagePoint::kAfterMapping, plugins, pipeline);
  mode.grid = map->grid;
  return mode;
}

}  // namespace

ModePipeline MakePipeline(const RunOptions& options, const PriorMap* map, Plugins* plugins) {
  if (options.mode == Mode::kLocalize) return MakeLocalizePipeline(options, map, plugins);
  if (plugins && !plugins->likelihood_terms.empty() && !UsesFilter(options.mode))
    throw std::invalid_argument("likelihood terms need the particle filter: mode " + ToString(options.mode) +
                                " has none (modes raslam, raslam+lc and localize have it)");
  const bool resume = map != nullptr;
  if (resume && (!map->grid || !options.grid_enabled))
    throw std::invalid_argument("going on mapping in a saved map needs its occupancy grid");
  if (resume && options.mode == Mode::kRaslamLc)
    throw std::invalid_argument(
        "mode raslam+lc cannot go on in a saved map: the saved run keeps no keyframe "
        "scans to rebuild the map from after a loop closure (use mode raslam)");
  auto submap = std::make_shared<registration::LocalSubmap>(options.submap);
  std::shared_ptr<grid::OccupancyGrid> grid;
  if (resume) {
    grid = map->grid;
  } else if (options.grid_enabled) {
    grid = std::make_shared<grid::OccupancyGrid>(options.grid);
  }
  std::shared_ptr<ramf::FeatureMap> features;
  if (UsesFilter(options.mode))
    features = resume && map->features ? map->features : std::make_shared<ramf::FeatureMap>(options.feature_map);
  std::shared_ptr<loop_closure::LoopCloser> closer;
  if (options.mode == Mode::kRaslamLc) closer = std::make_shared<loop_closure::LoopCloser>(options.loop_closure);
  ModePipeline mode;
  Pipeline& pipeline = mode.pipeline;
  pipeline.Add(std::make_unique<PreprocessStage>(options.preprocess));
  AddStagesAt(StagePoint::kAfterPreprocessing, plugins, pipeline);
  if (features) pipeline.Add(std::make_unique<FeatureExtractionStage>(options.features));
  ScanMatchOptions scan_match = options.scan_match;
  scan_match.map_corrects_the_pose = options.mode != Mode::kIcp;
  pipeline.Add(std::make_unique<MotionStage>(scan_match, options.odometry_noise, options.odometry_gate, submap));
  if (grid) pipeline.Add(std::make_unique<MovingObjectFilterStage>(grid, options.moving_objects));
  if (options.mode == Mode::kIcpGrid && grid)
    pipeline.Add(std::make_unique<GridRefineStage>(grid, options.grid_refine));
  if (UsesFilter(options.mode))
    pipeline.Add(std::make_unique<GpfStage>(
        std::make_shared<gpf::Localizer>(grid, features, options.localization, TermsOf(plugins))));
  if (resume) {
    mode.tracker = std::make_shared<relocalization::MapTracker>(grid, submap, options.relocalization,
                                                                options.start_map_from_robot);
    pipeline.Add(std::make_unique<RelocalizationStage>(mode.tracker));
  }
  AddStagesAt(StagePoint::kAfterLocalization, plugins, pipeline);
  if (grid) pipeline.Add(std::make_unique<GridUpdateStage>(grid));
  if (features) pipeline.Add(std::make_unique<FeatureMapUpdateStage>(features));
  pipeline.Add(std::make_unique<SubmapUpdateStage>(submap));
  std::shared_ptr<loop_closure::MapCorrector> corrector;
  if (closer) {
    corrector = std::make_shared<loop_closure::MapCorrector>(closer, grid, features, submap);
    pipeline.Add(std::make_unique<LoopClosureStage>(corrector));
  }
  AddStagesAt(StagePoint::kAfterMapping, plugins, pipeline);
  mode.grid = grid;
  mode.features = features;
  mode.loop_closer = closer;
  mode.map_corrector = corrector;
  return mode;
}

Latency LatencyOf(const FrameTimes& times) {
  Latency latency;
  const std::vector<float>& s = times.seconds;
  if (s.empty()) return latency;
  const auto longest = std::max_element(s.begin(), s.end());
  latency.max_seconds = *longest;
  latency.max_frame = static_cast<std::size_t>(longest - s.begin());
  std::vector<float> sorted = s;
  std::sort(sorted.begin(), sorted.end());
  latency.median_seconds = sorted[sorted.size() / 2];
  const std::size_t rank = static_cast<std::size_t>(std::ceil(0.99 * static_cast<double>(sorted.size())));
  latency.p99_seconds = sorted[std::max<std::size_t>(rank, 1) - 1];
  const std::size_t tenth = std::max<std::size_t>(1, s.size() / 10);
  const auto mean = [](auto first, auto last) {
    return std::accumulate(first, last, 0.0) / static_cast<double>(last - first);
  };
  latency.first_tenth_mean_seconds = mean(s.begin(), s.begin() + static_cast<std::ptrdiff_t>(tenth));
  latency.last_tenth_mean_seconds = mean(s.end() - static_cast<std::ptrdiff_t>(tenth), s.end());
  return latency;
}

void ValidateRunOptions(const RunOptions& options) {
  RunOptions all = options;
  all.mode = Mode::kRaslamLc;  // the mode with the most components
  all.grid_enabled = true;
  MakePipeline(all);
  const grid::LikelihoodFieldMatcher grid_refine(options.grid_refine);
  auto grid = std::make_shared<grid::OccupancyGrid>(options.grid);
  const relocalization::MapTracker tracker(grid, std::make_shared<registration::LocalSubmap>(options.submap),
                                           options.relocalization, std::nullopt);
}

RunSummary Run(FrameSource& source, const RunOptions& options, const Progress& progress, const PriorMap* map,
               Plugins* plugins) {
  Plugins none;
  Plugins& added = plugins ? *plugins : none;
  std::unique_ptr<Slam> slam =
      map ? std::make_unique<Slam>(options, *map, std::move(added)) : std::make_unique<Slam>(options, std::move(added));
  Frame frame;
  while (source.Next(frame)) {
    slam->AddFrame(frame);
    if (progress) progress(frame, slam->SummarySoFar());
  }
  return slam->Summary();
}

}  // namespace raslam::pipeline
