#pragma once

// Writes frames as a CARMEN log that CarmenReader reads back: one ROBOTLASER1 line per frame,
//   ROBOTLASER1 laser_type start_angle field_of_view angular_resolution maximum_range accuracy
//     remission_mode num_readings r_0 ... r_{n-1} num_remissions laser_pose_x laser_pose_y
//     laser_pose_theta robot_pose_x robot_pose_y robot_pose_theta laser_tv laser_rv
//     forward_safety_dist side_safety_dist turn_axis timestamp hostname logger_timestamp
// ROBOTLASER1 carries the laser's maximum range (FLASER does not: readers assume one), the beam
// layout and the odometry pose of the robot with each scan.

#include <memory>
#include <string>

#include "raslam/core/frame.hpp"

namespace raslam::io {

class AtomicFile;

class CarmenLogWriter {
 public:
  /// A log at `path` of a laser that sees up to `maximum_range_meters` (readings at or beyond it
  /// are no-returns). The file appears only at Commit(). Throws OutputError when the temporary
  /// file cannot be created, std::invalid_argument for a range that is not positive.
  CarmenLogWriter(const std::string& path, double maximum_range_meters);
  ~CarmenLogWriter();
  CarmenLogWriter(const CarmenLogWriter&) = delete;
  CarmenLogWriter& operator=(const CarmenLogWriter&) = delete;

  /// One ROBOTLASER1 line: the scan (ranges to the millimetre), the laser pose (the odometry pose
  /// composed with the mounting) and the robot's odometry pose, zero when the frame has none (read
  /// such a log with odometry off). Throws OutputError for a timestamp that is not one field, or
  /// a non-finite pose or range.
  void Write(const Frame& frame);

  /// Throws OutputError when a write or the rename failed.
  void Commit();

 private:
  std::string path_;
  double maximum_range_meters_;
  std::unique_ptr<AtomicFile> file_;
  std::string line_;
};

}  // namespace raslam::io
