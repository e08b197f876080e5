#include <cmath>
#include <stdexcept>

#include "raslam/pipeline/stages.hpp"

namespace raslam::pipeline {

GridRefineStage::GridRefineStage(std::shared_ptr<const grid::OccupancyGrid> grid,
                                 const grid::LikelihoodFieldMatcherOptions& options)
    : Stage("grid_refine"), grid_(std::move(grid)), matcher_(options) {
  if (!grid_) throw std::invalid_argument("GridRefineStage needs a grid");
}

void GridRefineStage::ProcessFrame(Frame& frame) {
  frame.correction = CorrectionSummary{};
  if (!frame.previous_map_from_robot) return;  // the first scan defines the map
  // Along a held degenerate axis (ScanMatchOptions::hold_degenerate_axis) the likelihood field
  // is biased, and the registered pose's uncertainty there is the odometry's or the motion
  // model's: left alone.
  frame.correction.attempted = true;
  if (!frame.match.degenerate_direction_map.isZero()) {
    frame.correction.failure = "a degenerate match held along its axis: the registered pose stands";
    return;
  }
  const PoseGaussian registered = RegisteredPose(frame);
  const grid::LikelihoodFieldMatch match = matcher_.Match(*grid_, frame.points_robot, registered.mean, &registered);
  frame.correction.map_matched = match.accepted;
  frame.correction.failure = match.failure;
  if (match.accepted) frame.map_from_robot.mean = match.map_from_robot;
}

GpfStage::GpfStage(std::shared_ptr<gpf::Localizer> localizer) : Stage("gpf"), localizer_(std::move(localizer)) {
  if (!localizer_) throw std::invalid_argument("GpfStage needs a localizer");
}

void GpfStage::ProcessFrame(Frame& frame) { localizer_->Correct(frame); }

FeatureMapUpdateStage::FeatureMapUpdateStage(std::shared_ptr<ramf::FeatureMap> features)
    : Stage("feature_map_update"), features_(std::move(features)) {
  if (!features_) throw std::invalid_argument("FeatureMapUpdateStage needs a feature map");
}

void FeatureMapUpdateStage::ProcessFrame(Frame& frame) {
  if (frame.features.empty() || frame.localization == MapLocalization::kLost) return;
  // Frames before the filter (the first) or without it, and frames whose belief was replaced
  // after the filter associated (relocalization), associate here, at the final pose.
  if (frame.feature_associations.size() != frame.features.size() || frame.belief_reset)
    frame.feature_associations = features_->Associate(frame.features, frame.map_from_robot);
  features_->Update(frame.features, frame.feature_associations, frame.map_from_robot, frame.robot_from_laser);
}

FeatureExtractionStage::FeatureExtractionStage(const FeatureExtractionOptions& options)
    : Stage("feature_extraction"), options_(options), extractor_(options.extractor) {}

void FeatureExtractionStage::ProcessFrame(Frame& frame) {
  if (frame.scan.ranges_meters.empty()) return;  // the source's own detections stand
  frame.features.clear();
  if (!options_.enabled) return;
  const Eigen::Matrix2d rotation = frame.robot_from_laser.rotation();
  for (FeatureObservation tree : extractor_.Extract(frame.scan)) {
    // The extractor works in the laser frame; range and bearing stay as the laser saw them.
    tree.center_robot = frame.robot_from_laser * tree.center_robot;
    tree.covariance = rotation * tree.covariance * rotation.transpose();
    tree.center_radius_covariance = rotation * tree.center_radius_covariance;
    frame.features.push_back(tree);
  }
}

MovingObjectFilterStage::MovingObjectFilterStage(std::shared_ptr<const grid::OccupancyGrid> grid,
                                                 const MovingObjectFilterOptions& options)
    : Stage("moving_object_filter"), grid_(std::move(grid)), options_(options) {
  if (!grid_) throw std::invalid_argument("MovingObjectFilterStage needs a grid");
  if (!(options.max_free_probability > 0.0 && options.max_free_probability < 0.5))
    throw std::invalid_argument("MovingObjectFilterOptions.max_free_probability must be in (0, 0.5)");
  if (options.margin_cells < 0) throw std::invalid_argument("MovingObjectFilterOptions.margin_cells must be >= 0");
  max_log_odds_ = std::log(options.max_free_probability / (1.0 - options.max_free_probability));
}

void MovingObjectFilterStage::ProcessFrame(Frame& frame) {
  if (!options_.enabled || grid_->scans_inserted() < options_.min_scans_in_map) return;
  if (frame.point_beams.size() != frame.points_robot.size())
    throw std::logic_error("moving_object_filter: points and beams differ in number");
  std::size_t kept = 0;
  for (std::size_t i = 0; i < frame.points_robot.size(); ++i) {
    const Eigen::Vector2d point_map = frame.map_from_robot.mean * frame.points_robot[i].cast<double>();
    if (grid_->IsSeenFree(point_map, max_log_odds_, options_.margin_cells)) {
      frame.dropped_beams.push_back(frame.point_beams[i]);
      continue;
    }
    frame.points_robot[kept] = frame.points_robot[i];
    frame.point_beams[kept] = frame.point_beams[i];
    ++kept;
  }
  frame.points_robot.resize(kept);
  frame.point_beams.resize(kept);
}

GridUpdateStage::GridUpdateStage(std::shared_ptr<grid::OccupancyGrid> grid)
    : Stage("grid_update"), grid_(std::move(grid)) {
  if (!grid_) throw std::invalid_argument("GridUpdateStage needs a grid");
}

void GridUpdateStage::ProcessFrame(Frame& frame) {
  if (frame.localization == MapLocalization::kLost) return;  // a resumed map waits for the pose in it
  // A scan without a single return is a blinded or failed laser, not open space all around:
  // inserting its no-returns would clear the walls near the robot.
  if (frame.points_robot.empty()) return;
  if (frame.dropped_beams.empty()) {
    grid_->InsertScan(frame.scan, frame.map_from_laser());
    return;
  }
  // A dropped beam becomes an invalid reading, which carries no information.
  LaserScan scan = frame.scan;
  for (const std::size_t beam : frame.dropped_beams) scan.ranges_meters[beam] = 0.0f;
  grid_->InsertScan(scan, frame.map_from_laser());
}

LoopClosureStage::LoopClosureStage(std::shared_ptr<loop_closure::MapCorrector> corrector)
    : Stage("loop_closure"), corrector_(std::move(corrector)) {
  if (!corrector_) throw std::invalid_argument("LoopClosureStage needs a map corrector");
}

void LoopClosureStage::ProcessFrame(Frame& frame) { corrector_->Update(frame); }

}  // namespace raslam::pipeline
