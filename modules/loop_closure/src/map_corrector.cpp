#include "raslam/loop_closure/map_corrector.hpp"

#include <chrono>
#include <stdexcept>
#include <utility>

#include "map_rebuild.hpp"

namespace raslam::loop_closure {

MapCorrector::MapCorrector(std::shared_ptr<LoopCloser> closer, std::shared_ptr<grid::OccupancyGrid> grid,
                           std::shared_ptr<ramf::FeatureMap> features,
                           std::shared_ptr<registration::LocalSubmap> submap)
    : closer_(std::move(closer)), grid_(std::move(grid)), features_(std::move(features)), submap_(std::move(submap)) {
  if (!closer_) throw std::invalid_argument("MapCorrector needs a loop closer");
  if (!submap_) throw std::invalid_argument("MapCorrector needs a submap");
}

MapCorrector::~MapCorrector() = default;

LoopClosureEvent MapCorrector::Update(Frame& frame) {
  const LoopClosureEvent event =
      front_moved_ ? closer_->Update(frame, graph_from_front_ * frame.map_from_robot.mean) : closer_->Update(frame);
  if (event.keyframe_added) front_poses_.push_back(frame.map_from_robot.mean);
  AnchorLandmarks(frame);
  const auto start = std::chrono::steady_clock::now();
  if (event.optimized) {
    graph_from_front_ = front_moved_ ? event.correction * graph_from_front_ : event.correction;
    front_moved_ = true;
    if (rebuild_) {
      since_rebuild_ = since_rebuild_moved_ ? event.correction * since_rebuild_ : event.correction;
      since_rebuild_moved_ = true;
    }
    rebuild_wanted_ = rebuild_wanted_ || (grid_ && event.rebuild_maps);
  }
  if (rebuild_) {
    FeedRebuild();
    if (--rebuild_frames_left_ == 0) FinishRebuild(&frame);
  } else if (front_moved_) {
    if (rebuild_wanted_ && closer_->options().rebuild_scans_per_frame > 0) {
      StartRebuild();
    } else {
      if (rebuild_wanted_) RebuildNow();
      MoveFront(graph_from_front_, GraphPoses(), &frame);
    }
  }
  map_rebuild_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return event;
}

void MapCorrector::Finish() {
  if (rebuild_) FinishRebuild(nullptr);
  if (!front_moved_) return;
  if (rebuild_wanted_) RebuildNow();
  MoveFront(graph_from_front_, GraphPoses(), nullptr);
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

std::vector<Pose2> MapCorrector::GraphPoses() const {
  std::vector<Pose2> poses;
  poses.reserve(closer_->keyframes().size());
  for (const Keyframe& k : closer_->keyframes()) poses.push_back(k.map_from_robot);
  return poses;
}

std::vector<grid::OccupancyGrid::PlacedScan> MapCorrector::KeyframeScans() const {
  std::vector<grid::OccupancyGrid::PlacedScan> scans;
  scans.reserve(closer_->keyframes().size());
  for (const Keyframe& k : closer_->keyframes())
    if (!k.points_robot.empty()) scans.push_back({&k.scan, k.map_from_robot * k.robot_from_laser});
  return scans;
}

void MapCorrector::RebuildNow() {
  ++map_rebuilds_;
  rebuild_wanted_ = false;
  grid_->Clear();
  grid_->InsertScans(KeyframeScans());
}

void MapCorrector::StartRebuild() {
  const LoopCloserOptions& options = closer_->options();
  ++map_rebuilds_;
  rebuild_wanted_ = false;
  rebuild_ = std::make_unique<internal::MapRebuild>(grid_->options(), options.rebuild_on_worker_thread);
  rebuild_poses_ = GraphPoses();
  const std::vector<grid::OccupancyGrid::PlacedScan> scans = KeyframeScans();
  for (const grid::OccupancyGrid::PlacedScan& placed : scans) rebuild_->Add(*placed.scan, placed.map_from_laser);
  rebuild_graph_from_front_ = graph_from_front_;
  since_rebuild_ = Pose2();
  since_rebuild_moved_ = false;
  const std::size_t per_frame = options.rebuild_scans_per_frame;
  rebuild_frames_left_ = std::max<std::size_t>(1, (scans.size() + per_frame - 1) / per_frame);
  grid_->StartJournal();
}

void MapCorrector::QueueJournal() {
  // In the frame the rebuild places the keyframes in.
  for (grid::OccupancyGrid::JournalEntry& entry : grid_->TakeJournal())
    rebuild_->Add(std::move(entry.scan), rebuild_graph_from_front_ * entry.map_from_laser);
}

void MapCorrector::FeedRebuild() {
  // One more than the share per frame, so that the scans since never pile up for the last frame.
  QueueJournal();
  rebuild_->Step(closer_->options().rebuild_scans_per_frame + 1);
}

void MapCorrector::FinishRebuild(Frame* frame) {
  QueueJournal();
  grid_->StopJournal();
  rebuild_->FinishInto(*grid_);
  rebuild_.reset();
  MoveFront(rebuild_graph_from_front_, rebuild_poses_, frame);
  // What the graph moved by since the rebuild started is left for the frames that follow.
  graph_from_front_ = since_rebuild_;
  front_moved_ = since_rebuild_moved_;
}

void MapCorrector::MoveFront(const Pose2& front_correction, const std::vector<Pose2>& keyframe_poses, Frame* frame) {
  if (frame) {
    // An exact rigid move of the belief: its covariance rotates with it.
    frame->map_from_robot = Compose(PoseGaussian{front_correction, Eigen::Matrix3d::Zero()}, frame->map_from_robot);
    frame->belief_moved = front_correction;
  }
  submap_->Transform(front_correction);
  // Where each keyframe goes: its pose on the graph, or for one newer than those, where the
  // front end's correction takes it.
  std::vector<Pose2> placed(front_poses_.size());
  for (std::size_t k = 0; k < front_poses_.size(); ++k)
    placed[k] = k < keyframe_poses.size() ? keyframe_poses[k] : front_correction * front_poses_[k];
  if (features_) {
    for (std::size_t i = 0; i < features_->landmarks().size(); ++i) {
      const auto anchor = landmark_anchors_.find(features_->landmarks()[i].id);
      if (anchor == landmark_anchors_.end()) continue;
      const std::size_t k = anchor->second.keyframe;
      features_->MoveLandmark(i, placed[k] * front_poses_[k].inverse());
    }
    features_->Fuse();
  }
  front_poses_ = std::move(placed);
  graph_from_front_ = Pose2();
  front_moved_ = false;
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
