#include "raslam/registration/local_submap.hpp"

#include <cmath>
#include <stdexcept>

#include "raslam/registration/icp_scan_matcher.hpp"

namespace raslam::registration {

LocalSubmap::LocalSubmap(const LocalSubmapOptions& options) : options_(options), cloud_(new Cloud) {
  if (options.max_scans < 1) throw std::invalid_argument("LocalSubmapOptions.max_scans must be >= 1");
  if (options.min_translation_meters < 0.0)
    throw std::invalid_argument("LocalSubmapOptions.min_translation_meters must be >= 0");
  if (options.min_rotation_radians < 0.0)
    throw std::invalid_argument("LocalSubmapOptions.min_rotation_radians must be >= 0");
}

bool LocalSubmap::Offer(const Points& points_robot, const Pose2& map_from_robot) {
  if (!scans_.empty()) {
    const Pose2 moved = Between(scans_.back().map_from_robot, map_from_robot);
    if (moved.translation().norm() < options_.min_translation_meters &&
        std::abs(moved.theta()) < options_.min_rotation_radians) {
      return false;
    }
  }
  scans_.push_back({map_from_robot, points_robot});
  if (scans_.size() > options_.max_scans) scans_.pop_front();
  Rebuild();
  return true;
}

void LocalSubmap::Transform(const Pose2& correction) {
  if (scans_.empty()) return;
  for (Scan& scan : scans_) scan.map_from_robot = correction * scan.map_from_robot;
  Rebuild();
}

void LocalSubmap::Rebuild() {
  // A fresh cloud, so a matcher still holding the previous one keeps a consistent target.
  auto cloud = std::make_shared<Cloud>();
  std::size_t total = 0;
  for (const Scan& scan : scans_) total += scan.points_robot.size();
  cloud->points.reserve(total);
  for (const Scan& scan : scans_) AppendToCloud(scan.points_robot, scan.map_from_robot, 1, cloud.get());
  cloud->width = static_cast<std::uint32_t>(cloud->points.size());  // also when there is no scan
  cloud->height = 1;
  cloud->is_dense = true;
  cloud_ = cloud;
  ++version_;
}

}  // namespace raslam::registration
