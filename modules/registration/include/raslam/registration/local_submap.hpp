#pragma once

#include <cstddef>
#include <deque>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <Eigen/Core>

#include "raslam/core/frame.hpp"
#include "raslam/core/pose2.hpp"

namespace raslam::registration {

struct LocalSubmapOptions {
  /// Scans kept in the submap; the oldest drops out.
  std::size_t max_scans = 10;
  /// A scan joins the submap only after the robot moved this far, or turned this much, since the
  /// last scan that joined (the first scan always joins).
  double min_translation_meters = 1.0;
  double min_rotation_radians = 0.5;
};

/// The target of scan matching: the last few scans that moved the robot enough, in the map frame.
class LocalSubmap {
 public:
  using Cloud = pcl::PointCloud<pcl::PointXYZ>;
  using Points = std::vector<Eigen::Vector2f, Eigen::aligned_allocator<Eigen::Vector2f>>;

  /// Throws std::invalid_argument naming the offending option.
  explicit LocalSubmap(const LocalSubmapOptions& options = {});

  /// Offers a scan (points in the robot frame) at its final pose; returns true when it joined.
  bool Offer(const Points& points_robot, const Pose2& map_from_robot);

  /// Moves every scan of the submap by `correction` (map_from_robot ← correction ·
  /// map_from_robot): after a loop closure the recent path moves with the current pose.
  void Transform(const Pose2& correction);

  bool empty() const { return scans_.empty(); }
  /// All points of the submap in the map frame; rebuilt only when a scan joined.
  Cloud::ConstPtr cloud() const { return cloud_; }
  /// Increases whenever the cloud changes, so a matcher knows when to reset its target.
  std::size_t version() const { return version_; }

 private:
  struct Scan {
    Pose2 map_from_robot;
    Points points_robot;
  };
  void Rebuild();

  const LocalSubmapOptions options_;
  std::deque<Scan> scans_;
  Cloud::Ptr cloud_;
  std::size_t version_ = 0;
};

}  // namespace raslam::registration
