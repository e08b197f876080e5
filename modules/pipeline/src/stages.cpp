#include "raslam/pipeline/stages.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include <Eigen/Eigenvalues>

namespace raslam::pipeline {

PreprocessStage::PreprocessStage(const PreprocessOptions& options) : Stage("preprocess"), options_(options) {
  if (!(options.min_range_meters >= 0.0))
    throw std::invalid_argument("PreprocessOptions.min_range_meters must be >= 0");
  if (!(options.max_range_meters > options.min_range_meters))
    throw std::invalid_argument("PreprocessOptions.max_range_meters must be > min_range_meters");
}

void PreprocessStage::ProcessFrame(Frame& frame) {
  const LaserScan& scan = frame.scan;
  const double max_range = std::min(options_.max_range_meters, scan.no_return_range_meters);
  const Eigen::Matrix2f rotation = frame.robot_from_laser.rotation().cast<float>();
  const Eigen::Vector2f translation = frame.robot_from_laser.translation().cast<float>();
  frame.points_robot.clear();
  frame.points_robot.reserve(scan.ranges_meters.size());
  frame.point_beams.clear();
  frame.dropped_beams.clear();
  frame.feature_associations.clear();
  for (std::size_t i = 0; i < scan.ranges_meters.size(); ++i) {
    const double range = scan.ranges_meters[i];
    if (!(range >= options_.min_range_meters && range < max_range)) continue;  // drops NaN too
    const double angle = scan.angle_min_radians + static_cast<double>(i) * scan.angle_increment_radians;
    const Eigen::Vector2f in_laser(static_cast<float>(range * std::cos(angle)),
                                   static_cast<float>(range * std::sin(angle)));
    frame.points_robot.push_back(rotation * in_laser + translation);
    frame.point_beams.push_back(i);
  }
}

MotionStage::MotionStage(const ScanMatchOptions& options, const registration::OdometryNoiseOptions& odometry_noise,
                         const OdometryGateOptions& odometry_gate,
                         std::shared_ptr<const registration::LocalSubmap> submap)
    : Stage("motion"), estimator_(options, odometry_noise, odometry_gate, std::move(submap)) {}

void MotionStage::CheckInputs(const Frame& frame) const {
  if (frame.previous_map_from_robot && !frame.previous_map_from_robot->covariance.allFinite())
    throw std::logic_error("motion: the previous pose belief is not finite");
}

void MotionStage::ProcessFrame(Frame& frame) { estimator_.Estimate(frame); }

SubmapUpdateStage::SubmapUpdateStage(std::shared_ptr<registration::LocalSubmap> submap)
    : Stage("submap_update"), submap_(std::move(submap)) {
  if (!submap_) throw std::invalid_argument("SubmapUpdateStage needs a submap");
}

void SubmapUpdateStage::ProcessFrame(Frame& frame) {
  if (frame.points_robot.empty()) return;  // a frame without scan points adds nothing to match
  submap_->Offer(frame.points_robot, frame.map_from_robot.mean);
}

}  // namespace raslam::pipeline
