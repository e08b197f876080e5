#include <cmath>
#include <stdexcept>

#include "raslam/pipeline/stages.hpp"

namespace raslam::pipeline {
namespace {

/// The registered pose with the uncertainty of u_k alone (the previous pose held fixed), in map
/// coordinates: what the scan match says about this pose, before the map has a say.
PoseGaussian RegisteredPose(const Frame& frame) {
  return Compose(PoseGaussian{frame.previous_map_from_robot->mean, Eigen::Matrix3d::Zero()},
                 frame.increment);
}

/// The proposal's matcher minimises −log(prior × grid term): the term's σ and Huber threshold,
/// the rest as set.
grid::LikelihoodFieldMatcherOptions ProposerOptions(const LocalizationOptions& options) {
  grid::LikelihoodFieldMatcherOptions proposer = options.proposal;
  proposer.sigma_meters = options.grid_term.sigma_meters;
  proposer.huber_meters = options.grid_term.huber_meters;
  return proposer;
}

}  // namespace

GridRefineStage::GridRefineStage(std::shared_ptr<const grid::OccupancyGrid> grid,
                                 const grid::LikelihoodFieldMatcherOptions& options)
    : Stage("grid_refine"), grid_(std::move(grid)), matcher_(options) {
  if (!grid_) throw std::invalid_argument("GridRefineStage needs a grid");
}

void GridRefineStage::ProcessFrame(Frame& frame) {
  frame.correction = CorrectionSummary{};
  if (!frame.previous_map_from_robot) return;  // the first scan defines the map
  const PoseGaussian registered = RegisteredPose(frame);
  const grid::LikelihoodFieldMatch match =
      matcher_.Match(*grid_, frame.points_robot, registered.mean, &registered);
  frame.correction.attempted = true;
  frame.correction.map_matched = match.accepted;
  frame.correction.failure = match.failure;
  if (match.accepted) frame.map_from_robot.mean = match.map_from_robot;
}

GpfStage::GpfStage(std::shared_ptr<const grid::OccupancyGrid> grid, const LocalizationOptions& options)
    : Stage("gpf"),
      grid_(std::move(grid)),
      options_(options),
      filter_(options.filter),
      grid_term_(grid_, options.grid_term),
      proposer_(ProposerOptions(options)),
      refiner_(options.refine) {}

void GpfStage::ProcessFrame(Frame& frame) {
  frame.correction = CorrectionSummary{};
  if (!frame.previous_map_from_robot) return;  // the first pose is the map origin, exactly
  const PoseGaussian prior = filter_.Predict(*frame.previous_map_from_robot, frame.increment);
  grid_term_.SetScan(frame.points_robot);
  // The proposal: the maximum of prior × grid likelihood found by Gauss-Newton from the
  // registered pose, with the inverse Hessian as covariance (a Laplace approximation of the
  // posterior), so that the samples land where the weights are large. Without a usable map
  // (too few points near it, or an implausible correction) it is the registered pose with u_k's
  // uncertainty.
  PoseGaussian proposal = RegisteredPose(frame);
  const grid::LikelihoodFieldMatch mode =
      proposer_.Match(*grid_, grid_term_.points(), proposal.mean, &prior);
  if (mode.accepted) {
    proposal.mean = mode.map_from_robot;
    proposal.covariance = mode.information.inverse();
  }
  const gpf::UpdateResult update = filter_.Update(prior, proposal, {&grid_term_});
  frame.map_from_robot = update.posterior;
  frame.correction.attempted = true;
  frame.correction.map_matched = mode.accepted;
  frame.correction.failure = mode.failure;
  frame.correction.effective_sample_size = update.effective_sample_size;
  frame.correction.low_effective_sample_size = update.low_effective_sample_size;
  if (options_.refine_mean) {
    const grid::LikelihoodFieldMatch match =
        refiner_.Match(*grid_, frame.points_robot, frame.map_from_robot.mean);
    if (match.accepted) frame.map_from_robot.mean = match.map_from_robot;
  }
}

MovingObjectFilterStage::MovingObjectFilterStage(std::shared_ptr<const grid::OccupancyGrid> grid,
                                                 const MovingObjectFilterOptions& options)
    : Stage("moving_object_filter"), grid_(std::move(grid)), options_(options) {
  if (!grid_) throw std::invalid_argument("MovingObjectFilterStage needs a grid");
  if (!(options.max_free_probability > 0.0 && options.max_free_probability < 0.5))
    throw std::invalid_argument("MovingObjectFilterOptions.max_free_probability must be in (0, 0.5)");
  if (options.margin_cells < 0)
    throw std::invalid_argument("MovingObjectFilterOptions.margin_cells must be >= 0");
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
  if (frame.dropped_beams.empty()) {
    grid_->InsertScan(frame.scan, frame.map_from_laser());
    return;
  }
  // A dropped beam becomes an invalid reading, which carries no information.
  LaserScan scan = frame.scan;
  for (const std::size_t beam : frame.dropped_beams) scan.ranges_meters[beam] = 0.0f;
  grid_->InsertScan(scan, frame.map_from_laser());
}

}  // namespace raslam::pipeline
