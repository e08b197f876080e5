#include "raslam/relocalization/map_tracker.hpp"

#include <stdexcept>
#include <utility>

namespace raslam::relocalization {

MapTracker::MapTracker(std::shared_ptr<const grid::OccupancyGrid> grid,
                       std::shared_ptr<registration::LocalSubmap> submap, const RelocalizationOptions& options,
                       std::optional<Pose2> start)
    : grid_(std::move(grid)),
      submap_(std::move(submap)),
      options_(options),
      start_(start),
      localizer_(grid_, options.global),
      start_refiner_(options.global.refine) {
  if (!(options.lost_agreement >= 0.0 && options.lost_agreement <= 1.0))
    throw std::invalid_argument("RelocalizationOptions::lost_agreement must be in [0, 1]");
  if (!(options.lost_after_seconds >= 0.0))
    throw std::invalid_argument("RelocalizationOptions::lost_after_seconds must be >= 0");
  if (!(options.start_stddev_meters > 0.0) || !(options.start_stddev_radians > 0.0))
    throw std::invalid_argument("RelocalizationOptions::start_stddev_meters and start_stddev_radians must be > 0");
  if (!submap_) throw std::invalid_argument("MapTracker: the submap is null");
}

void MapTracker::Reset(Frame& frame, const PoseGaussian& found) {
  // map_from_robot ← correction · map_from_robot, for the frame and the recent scans alike.
  const Pose2 correction = found.mean * frame.map_from_robot.mean.inverse();
  submap_->Transform(correction);
  frame.map_from_robot = found;
  frame.belief_reset = true;
}

void MapTracker::Start(Frame& frame) {
  tracking_ = false;
  disagreeing_since_seconds_.reset();
  localizer_.Reset();
  if (!start_) return;
  PoseGaussian start;
  start.mean = *start_;
  start.covariance = Eigen::Vector3d(options_.start_stddev_meters * options_.start_stddev_meters,
                                     options_.start_stddev_meters * options_.start_stddev_meters,
                                     options_.start_stddev_radians * options_.start_stddev_radians)
                         .asDiagonal();
  const grid::LikelihoodFieldMatch match = start_refiner_.Match(*grid_, frame.points_robot, start.mean, &start);
  if (match.accepted) start.mean = match.map_from_robot;
  Reset(frame, start);
  frame.belief_reset = false;  // nothing came before it
  tracking_ = true;
}

double MapTracker::CheckAgreement(const Frame& frame) {
  const double time = frame.time_seconds;
  const double agreement =
      MapAgreement(*grid_, frame.points_robot, frame.map_from_robot.mean, options_.global.inlier_distance_meters);
  // A scan without points says nothing either way (a blinded laser).
  if (agreement < options_.lost_agreement && !frame.points_robot.empty()) {
    if (!disagreeing_since_seconds_) disagreeing_since_seconds_ = time;
    if (time - *disagreeing_since_seconds_ >= options_.lost_after_seconds) {
      tracking_ = false;
      disagreeing_since_seconds_.reset();
      localizer_.Reset();
    }
  } else {
    disagreeing_since_seconds_.reset();
  }
  return agreement;
}

void MapTracker::Track(Frame& frame) {
  frame.belief_reset = false;
  std::optional<double> agreement;  // at frame.map_from_robot, once computed
  if (!frame.previous_map_from_robot) {
    Start(frame);
  } else if (tracking_) {
    agreement = CheckAgreement(frame);
  }
  if (!tracking_) {
    const Pose2 increment = frame.previous_map_from_robot ? frame.increment.mean : Pose2();
    if (const std::optional<PoseGaussian> found =
            localizer_.Update(frame.points_robot, increment, frame.time_seconds)) {
      Reset(frame, *found);
      agreement.reset();  // the pose moved
      tracking_ = true;
      frame.localization = MapLocalization::kFound;
    } else {
      frame.localization = MapLocalization::kLost;
    }
  } else {
    frame.localization = MapLocalization::kTracking;
  }
  frame.map_agreement = agreement ? *agreement
                                  : MapAgreement(*grid_, frame.points_robot, frame.map_from_robot.mean,
                                                 options_.global.inlier_distance_meters);
}

}  // namespace raslam::relocalization
