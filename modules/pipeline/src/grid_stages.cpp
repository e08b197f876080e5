#include <stdexcept>

#include "raslam/pipeline/stages.hpp"

namespace raslam::pipeline {

GridRefineStage::GridRefineStage(std::shared_ptr<const grid::OccupancyGrid> grid,
                                 const grid::LikelihoodFieldMatcherOptions& options)
    : Stage("grid_refine"), grid_(std::move(grid)), matcher_(options) {
  if (!grid_) throw std::invalid_argument("GridRefineStage needs a grid");
}

void GridRefineStage::ProcessFrame(Frame& frame) {
  if (!frame.previous_map_from_robot) return;  // the first scan defines the map
  const grid::LikelihoodFieldMatch match =
      matcher_.Match(*grid_, frame.points_robot, frame.map_from_robot.mean);
  if (match.accepted) frame.map_from_robot.mean = match.map_from_robot;
}

GpfStage::GpfStage(std::shared_ptr<const grid::OccupancyGrid> grid, const LocalizationOptions& options)
    : Stage("gpf"),
      grid_(std::move(grid)),
      options_(options),
      filter_(options.filter),
      grid_term_(grid_, options.grid_term),
      refiner_(options.refine) {}

void GpfStage::ProcessFrame(Frame& frame) {
  if (!frame.previous_map_from_robot) return;  // the first pose is the map origin, exactly
  const PoseGaussian prior = filter_.Predict(*frame.previous_map_from_robot, frame.increment);
  // The proposal: the registered pose (the mean ScanMatchStage wrote) with u_k's uncertainty.
  PoseGaussian proposal;
  proposal.mean = frame.map_from_robot.mean;
  proposal.covariance = frame.increment.covariance;
  grid_term_.SetScan(frame.points_robot);
  const gpf::UpdateResult update = filter_.Update(prior, proposal, {&grid_term_});
  frame.map_from_robot = update.posterior;
  if (options_.refine_mean) {
    const grid::LikelihoodFieldMatch match =
        refiner_.Match(*grid_, frame.points_robot, frame.map_from_robot.mean);
    if (match.accepted) frame.map_from_robot.mean = match.map_from_robot;
  }
}

GridUpdateStage::GridUpdateStage(std::shared_ptr<grid::OccupancyGrid> grid)
    : Stage("grid_update"), grid_(std::move(grid)) {
  if (!grid_) throw std::invalid_argument("GridUpdateStage needs a grid");
}

void GridUpdateStage::ProcessFrame(Frame& frame) { grid_->InsertScan(frame.scan, frame.map_from_laser()); }

}  // namespace raslam::pipeline
