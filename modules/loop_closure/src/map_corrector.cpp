#include "raslam/loop_closure/map_corrector.hpp"

#include <chrono>
#include <stdexcept>
#include <utility>

namespace raslam::loop_closure {

MapCorrector::MapCorrector(std::shared_ptr<LoopCloser> closer, std::shared_ptr<grid::OccupancyGrid> grid,
                           std::shared_ptr<ramf::FeatureMap> features,
                           std::shared_ptr<registration::LocalSubmap> submap)
    : closer_(std::move(closer)), grid_(std::move(grid)), features_(std::move(features)), submap_(std::move(submap)) {
  if (!closer_) throw std::invalid_argument("MapCorrector needs a loop closer");
  if (!submap_) throw std::invalid_argument("MapCorrector needs a submap");
}

LoopClosureEvent MapCorrector::Update(Frame& frame) {
  const LoopClosureEvent event = closer_->Update(frame);
  AnchorLandmarks(frame);
  if (!event.optimized) return event;
  // An exact rigid move of the belief: its covariance rotates with it.
  frame.map_from_robot = Compose(PoseGaussian{event.correction, Eigen::Matrix3d::Zero()}, frame.map_from_robot);
  frame.belief_moved = event.correction;
  submap_->Transform(event.correction);
  const auto start = std::chrono::steady_clock::now();
  MoveMaps(event);
  map_rebuild_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return event;
}

void MapCorrector::AnchorLandmarks(const Frame& frame) {
  // Only a frame with features changes how often the landmarks have been seen.
  if (!features_ || frame.features.empty()) return;
  const std::size_t keyframe = closer_->KeyframeOf(frame.index);
  for (const ramf::Landmark& l : features_->landmarks()) {
    LandmarkAnchor& anchor = landmark_anchors_[l.id];
    if (anchor.times_seen != l.times_seen) anchor = {l.times_seen, keyframe};
  }
}

void MapCorrector::MoveMaps(const LoopClosureEvent& event) {
  if (features_) {
    for (std::size_t i = 0; i < features_->landmarks().size(); ++i) {
      const auto anchor = landmark_anchors_.find(features_->landmarks()[i].id);
      if (anchor == landmark_anchors_.end()) continue;
      features_->MoveLandmark(i, event.keyframe_corrections[anchor->second.keyframe]);
    }
    features_->Fuse();
  }
  if (grid_ && event.rebuild_maps) {
    ++map_rebuilds_;
    grid_->Clear();
    std::vector<grid::OccupancyGrid::PlacedScan> scans;
    scans.reserve(closer_->keyframes().size());
    for (const Keyframe& k : closer_->keyframes())
      if (!k.points_robot.empty()) scans.push_back({&k.scan, k.map_from_robot * k.robot_from_laser});
    grid_->InsertScans(scans);
  }
}

void MapCorrector::CorrectTrajectory(std::vector<Pose2>* robot_path, Trajectory* laser_trajectory) const {
  const std::vector<Pose2> corrected = closer_->CorrectedPath();
  for (std::size_t i = 0; i < corrected.size() && i < robot_path->size(); ++i) {
    if (laser_trajectory && i < laser_trajectory->size()) {
      const Pose2 robot_from_laser = Between((*robot_path)[i], (*laser_trajectory)[i].pose);
      (*laser_trajectory)[i].pose = corrected[i] * robot_from_laser;
    }
    (*robot_path)[i] = corrected[i];
  }
}

}  // namespace raslam::loop_closure
