#include "raslam/io/carmen_writer.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "raslam/core/errors.hpp"
#include "raslam/io/atomic_file.hpp"
#include "text_fields.hpp"

namespace raslam::io {
namespace {

using internal::AppendFixed;

constexpr const char* kHostname = "raslam";
constexpr double kAccuracyMeters = 0.01;  // written for the format; no reader here uses it

void AppendField(double value, int decimals, std::string* line) {
  *line += ' ';
  AppendFixed(value, decimals, line);
}

void AppendPose(const Pose2& pose, std::string* line) {
  AppendField(pose.x(), 6, line);
  AppendField(pose.y(), 6, line);
  AppendField(pose.theta(), 6, line);
}

}  // namespace

CarmenLogWriter::CarmenLogWriter(const std::string& path, double maximum_range_meters)
    : path_(path), maximum_range_meters_(maximum_range_meters) {
  if (!(maximum_range_meters > 0.0) || !std::isfinite(maximum_range_meters)) {
    throw std::invalid_argument("CarmenLogWriter: maximum_range_meters must be finite and > 0");
  }
  file_ = std::make_unique<AtomicFile>(path);
}

CarmenLogWriter::~CarmenLogWriter() = default;

void CarmenLogWriter::Write(const Frame& frame) {
  const auto fail = [&](const std::string& what) {
    throw OutputError(path_, "frame " + std::to_string(frame.index) + " (" + frame.timestamp + "): " + what);
  };
  if (!internal::IsOneField(frame.timestamp)) fail("the timestamp cannot be written as a field");
  const Pose2 robot = frame.odom_from_robot.value_or(Pose2());
  const Pose2 laser = robot * frame.robot_from_laser;
  if (!IsFinite(robot) || !IsFinite(laser)) fail("a pose is not finite");
  const LaserScan& scan = frame.scan;
  const std::size_t n = scan.ranges_meters.size();
  line_.assign("ROBOTLASER1 0");
  AppendField(scan.angle_min_radians, 9, &line_);
  AppendField(n > 1 ? static_cast<double>(n - 1) * scan.angle_increment_radians : 0.0, 9, &line_);
  AppendField(scan.angle_increment_radians, 9, &line_);
  AppendField(maximum_range_meters_, 3, &line_);
  AppendField(kAccuracyMeters, 3, &line_);
  line_ += " 0 " + std::to_string(n);
  for (std::size_t i = 0; i < n; ++i) {
    const float range = scan.ranges_meters[i];
    if (!std::isfinite(range) || range < 0.0f) {
      fail("range " + std::to_string(i) + " is not a finite distance");
    }
    // A no-return (at or beyond the maximum range) is written as the maximum range itself.
    AppendField(std::min(static_cast<double>(range), maximum_range_meters_), 3, &line_);
  }
  line_ += " 0";  // no remissions
  AppendPose(laser, &line_);
  AppendPose(robot, &line_);
  line_ += " 0 0 0 0 0 ";  // laser_tv laser_rv forward_safety_dist side_safety_dist turn_axis
  line_ += frame.timestamp;
  line_ += ' ';
  line_ += kHostname;
  line_ += ' ';
  line_ += frame.timestamp;
  line_ += '\n';
  file_->stream() << line_;
}

void CarmenLogWriter::Commit() { file_->Commit(); }

}  // namespace raslam::io
