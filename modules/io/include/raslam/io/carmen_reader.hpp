#pragma once

#include <cstddef>
#include <map>
#include <memory>
#include <string>

#include "raslam/core/frame.hpp"

namespace raslam::io {

struct CarmenReaderOptions {
  /// Which laser becomes frames: 1 = front (FLASER, ROBOTLASER1, RAWLASER1), 2 = rear (RLASER,
  /// ROBOTLASER2, RAWLASER2), 3 and 4 = RAWLASER3/4. Messages of other lasers are checked and counted.
  int laser_id = 1;
  /// false: ODOM lines and the odometry fields of laser lines are ignored entirely.
  bool use_odometry = true;
  /// Readings at or beyond this are "no return" for messages that do not state their maximum
  /// range (FLASER, RLASER). 50 m suits the Freiburg logs: ACES writes 50.00, Intel 81.83 and
  /// MIT CSAIL 81.91 for no return, while no real reading there reaches 50 m.
  double no_return_range_meters = 50.0;
  /// A laser timestamp may lag the latest earlier timestamp of the same laser by up to this much;
  /// such lines are kept as recorded and counted in CarmenStats::time_regressions. The Intel log
  /// has 631 FLASER lines stamped up to 0.90 s before the scan preceding them.
  double max_time_regression_seconds = 5.0;
  /// Lines longer than this are malformed (guards against binary garbage).
  std::size_t max_line_bytes = 1 << 20;
};

/// Counts of what the reader saw, for the run report.
struct CarmenStats {
  std::size_t lines = 0;
  std::size_t frames = 0;  ///< laser messages of the chosen laser, returned as frames
  std::size_t other_laser_scans = 0;
  std::size_t odometry_messages = 0;
  std::size_t params = 0;
  std::size_t comments = 0;         ///< '#' lines and blank lines
  std::size_t skipped_unknown = 0;  ///< lines of unknown message types
  std::map<std::string, std::size_t> unknown_types;
  /// Laser messages stamped earlier than the previous message of the same laser (tolerated).
  std::size_t time_regressions = 0;
};

/// Streams a CARMEN log (gzip or plain text) as frames, one per laser message of the chosen laser.
///
/// FLASER/RLASER carry no angles: n beams span 180 degrees starting at -90 degrees, 1 degree apart
/// for n = 180 (the last beam at +89 degrees, as the Freiburg logs are read) and 180/(n-1) degrees
/// apart for odd n (both ends included: 361 beams at 0.5 degrees), 180/n degrees apart for other
/// even n. ROBOTLASER and RAWLASER state start angle, resolution and maximum range. The laser
/// mounting comes from the laser line's poses (ROBOTLASER: robot_pose⁻¹ · laser_pose) or from the
/// PARAMs read so far (FLASER/RLASER and RAWLASER1/2): robot_frontlaser_offset o gives (o, 0, 0);
/// the rear laser looks backwards and, as in CARMEN's robot_laser.c, its offset o is measured along
/// its own heading, giving (-o, 0, pi). RAWLASER3/4 are mounted at the robot origin. Odometry is the
/// robot pose of the laser line, or the latest ODOM for RAWLASER lines, which carry no pose.
///
/// Every malformed line throws InputError naming the file and line: too few or too many fields,
/// a non-number, NaN or infinity, a negative range, a beam count that disagrees with the fields,
/// a laser timestamp more than max_time_regression_seconds earlier than the latest one of the same
/// laser, binary data, a line longer than max_line_bytes. A file that cannot be read, is empty, or
/// holds no scan of the chosen laser, is an InputError too (line 0).
class CarmenReader : public FrameSource {
 public:
  CarmenReader(std::string path, CarmenReaderOptions options = {});
  ~CarmenReader() override;
  CarmenReader(const CarmenReader&) = delete;
  CarmenReader& operator=(const CarmenReader&) = delete;

  bool Next(Frame& frame) override;

  const std::string& path() const { return path_; }
  const CarmenStats& stats() const { return stats_; }

 private:
  class Impl;
  std::string path_;
  const CarmenReaderOptions options_;
  CarmenStats stats_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace raslam::io
