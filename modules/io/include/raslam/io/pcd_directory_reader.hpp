#pragma once

#include <cstddef>
#include <memory>
#include <string>

#include "raslam/core/frame.hpp"
#include "raslam/io/pcd_scan.hpp"

namespace raslam::io {

struct PcdDirectoryReaderOptions {
  /// false: odometry.tum is not read (it may be absent or malformed) and odom_from_robot stays
  /// empty.
  bool use_odometry = true;
  /// The range given to a beam that holds no point: the LaserScan's no-return value, so that such
  /// a beam is never an obstacle (the grid clears a short stretch along it, the tree extractor
  /// breaks its segments there, preprocessing drops it). Points at or beyond it read as
  /// no-returns too; 1000 m is beyond any planar laser.
  double no_return_range_meters = 1000.0;
  /// Bearings closer than this are one direction (two echoes of one beam, float noise), not two
  /// beams; below any laser's beam spacing.
  double same_bearing_radians = 1e-5;
  /// A cloud whose bearings would need more beams than this (a 3D cloud, an irregular point set)
  /// is an InputError rather than a huge scan.
  std::size_t max_beams = 100000;
};

/// Counts of what the reader saw, for a summary.
struct PcdDirectoryStats {
  std::size_t scans = 0;             ///< files in the sequence (all of them, read or not)
  std::size_t frames = 0;            ///< frames returned so far
  bool times_from_file = false;      ///< times.txt gave the times and the order
  std::size_t odometry_samples = 0;  ///< poses of odometry.tum (0 without it)
  /// Frames stamped before the first or after the last odometry sample: no odometry.
  std::size_t frames_outside_odometry = 0;
  std::size_t points = 0;  ///< points read (finite x and y, not at the origin)
  /// Points dropped because a nearer point fell into the same beam.
  std::size_t points_behind_nearer = 0;
};

/// Turns a cloud of planar points in the laser frame into a LaserScan of uniform beams.
///
/// The beam spacing is the median gap between consecutive sorted distinct bearings (the lower
/// median; bearings within `same_bearing_radians` are one). The first beam points at the first
/// bearing after the widest gap, going round the circle (the first bearing for a scan of less
/// than a full turn), and each point falls into the beam nearest to its bearing; the nearest
/// point of a beam gives its range, and a beam without a point gets `no_return_range_meters`.
/// The first angle and the spacing are then refined by a least-squares line through
/// (beam index, bearing) of the points, so the points of a regular scan (one per beam, missing
/// beams allowed, as long as most gaps are one beam) give back its beams to float precision.
/// Points whose x or y is not finite or that lie at the origin (no bearing) are skipped.
///
/// No point: a scan without beams. One distinct bearing: one beam, spacing 0. Throws
/// std::length_error when the layout needs more than `max_beams` beams, and
/// std::invalid_argument for invalid options. `points_behind_nearer`, when given, receives the
/// number of points dropped for a nearer one in their beam.
LaserScan PointsToLaserScan(const Points2f& points_laser, const PcdDirectoryReaderOptions& options = {},
                            std::size_t* points_behind_nearer = nullptr);

/// Streams a directory of PCD scans as frames, one scan per file, in time order.
///
/// Each file is a PCD of any point type with x, y, z (binary, ASCII or compressed; ReadPcdScan):
/// one scan's points in the laser frame, metres, z ignored. The laser is the robot
/// (robot_from_laser is the identity).
///
/// Times. When the directory holds `times.txt`, its lines `<file name> <seconds>` ('#' lines
/// and blank lines skipped; the name relative to the directory) give the files, their times and
/// their order, line by line; files not listed are not read. Otherwise every `*.pcd` file's name
/// is its time in seconds (`1234.567890.pcd`) and the files are taken in time order (ties by
/// name); other files are ignored. `timestamp` is the time's text as written (the name without
/// `.pcd`, or the seconds field), so stamps written by another tool come back unchanged;
/// `time_seconds` the same number.
///
/// Odometry. With `use_odometry`, `odometry.tum` in the directory (TUM lines, ReadTum, times not
/// decreasing) is interpolated at each scan time (linear in x, y and the heading's shortest
/// turn; a sample at the scan time exactly is used as is) into `odom_from_robot`, which stays
/// empty for scans before the first or after the last sample. No file, no odometry.
///
/// Scans. Each cloud becomes a LaserScan through PointsToLaserScan (the pipeline casts rays and
/// cuts segments along beams); the layout is that of each cloud. A cloud without any point
/// (a blinded laser) gives the previous scan's layout with every beam a no-return.
///
/// Errors are InputErrors naming the file and line (0 for a whole file): a missing or unreadable
/// directory, a directory without scans, a `*.pcd` name that is not a time (without times.txt),
/// a malformed times.txt line (not two fields, a time that is not a finite number, a file that
/// is not there or listed twice), a malformed odometry.tum (or one whose times decrease), an
/// unreadable PCD or one whose bearings need more than `max_beams` beams (when Next reads it).
class PcdDirectoryReader : public FrameSource {
 public:
  /// Lists the directory and reads times.txt and odometry.tum; the scans are read by Next.
  /// Throws InputError, and std::invalid_argument naming the field for invalid options.
  explicit PcdDirectoryReader(std::string directory, PcdDirectoryReaderOptions options = {});
  ~PcdDirectoryReader() override;
  PcdDirectoryReader(const PcdDirectoryReader&) = delete;
  PcdDirectoryReader& operator=(const PcdDirectoryReader&) = delete;

  bool Next(Frame& frame) override;

  const std::string& directory() const { return directory_; }
  const PcdDirectoryStats& stats() const { return stats_; }

 private:
  class Impl;
  std::string directory_;
  const PcdDirectoryReaderOptions options_;
  PcdDirectoryStats stats_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace raslam::io
