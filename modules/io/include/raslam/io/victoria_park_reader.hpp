#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "raslam/core/frame.hpp"

namespace raslam::io {

/// The car and sensor geometry of Victoria Park (ACFR's info.txt and car.bmp), and the noise
/// given to each tree detection. The robot frame is the centre of the rear axle, x forward,
/// y left.
struct VictoriaParkReaderOptions {
  /// Standard deviations of a detection's range and bearing. Repeated scans of the parked car
  /// scatter by about 0.03 m and 0.001 rad; the defaults are wider, for the trunk centre that
  /// the detector estimates from a diameter which changes with the viewpoint.
  double range_stddev_meters = 0.25;
  double bearing_stddev_radians = 0.0087;  ///< 0.5 degree: one laser beam
  double wheelbase_meters = 2.83;          ///< L: rear axle to front axle
  /// H: the wheel encoder's rear wheel, from the centre line, left positive. car.bmp puts the
  /// encoder and the laser on the same side; with the car drawn from above heading left, that
  /// is the car's left side. The data agree: the same trees seen five scans apart across a turn
  /// (> 0.25 rad), placed with the dead reckoning, lie 0.37 m² apart (mean squared) with
  /// H = +0.76 m, 0.97 m² with 0 and 1.6 m² with -0.76 m.
  double encoder_left_of_center_meters = 0.76;
  double laser_ahead_of_front_axle_meters = 0.95;  ///< a: the laser is L + a ahead of the robot
  /// b: left positive; the laser is on the encoder's side (car.bmp), the left. On the right it
  /// scatters the same trees more (0.51 m² against 0.37 m²; 0.41 m² on the centre line).
  double laser_left_of_center_meters = 0.5;
  /// false: odom_from_robot stays empty (the dead-reckoning file is still read for the time base).
  bool use_odometry = true;
};

/// Counts of what the reader saw, for the run report.
struct VictoriaParkStats {
  std::size_t frames = 0;
  std::size_t detections = 0;        ///< tree detections returned as features
  std::size_t odometry_samples = 0;  ///< aa3_dr rows read (all of them once Next returned false)
  /// Frames stamped before the first dead-reckoning sample (odometry at its origin) or after
  /// the last one (the last sample's speed and steering held).
  std::size_t frames_before_odometry = 0;
  std::size_t frames_after_odometry = 0;
  /// aa3 time minus the time written in the derived files, found when the reader is built.
  double time_offset_seconds = 0.0;
  /// Length of the rear-axle-centre path integrated up to the latest frame.
  double odometry_path_meters = 0.0;
};

/// Streams the Victoria Park data set (ACFR, Guivant & Nebot 2001) from its folder as frames: one
/// per laser scan in which trees were detected, in time order, with no raw ranges (`scan` is
/// empty; the raw laser file is not in the folder) and the scan's tree detections as `features`.
///
/// Reads three files of the folder (gzip or plain text):
/// - `original_mat/aa3_dr.txt.gz`: `time_ms speed_m_per_s steering_rad`, 40 Hz, '#' lines skipped;
/// - `derived/rfsslam_measurements.dat.gz`: `time_s range_m bearing_rad diameter_m`, one line per
///   detected tree, bearing 0 ... π with 0 to the right (centred bearing = bearing - π/2, left
///   positive), range from the laser to the trunk centre;
/// - `derived/rfsslam_inputs.dat.gz`: aa3_dr re-based as `time_s speed steering` (3, 3 and 4
///   decimals), which fixes the time base of the measurements (see below).
///
/// Time base. K. Leung's conversion wrote the measurements as laser time − first laser time +
/// 0.852 s and the inputs as aa3 time − first aa3 time + 0.973 s: both the times of ACFR's
/// own ASCII export (Sensors_manager.txt), whose zero is the first GPS fix (aa3 20.967 s). The
/// offset is taken from the data: first aa3_dr time minus first inputs time (20.967 s on the real
/// files), and every inputs line is checked against the aa3_dr line of the same rank (time within
/// 0.5 ms, speed and steering within their rounding); a mismatch, or a different line count, is an
/// InputError. That the measurements share this base was checked once on the real files: 7211 of
/// the 7230 scan times equal laser event times of Sensors_manager.txt exactly (the other 19 lie
/// after its end, 1545.182 s), where the GPS and DRS events are aa3 times − 20.967 s exactly; and
/// the range changes of trees seen in consecutive scans while driving straight fit the wheel
/// speed best when the dead reckoning is read 40 ms before the scan stamps (under two 25 ms
/// steps; shifts of ±1 s more than double the misfit). Frames are stamped in aa3 time:
/// `timestamp` is the aa3 milliseconds / 1000 with three decimals ("21.819"), `time_seconds`
/// the same number.
///
/// Features: `center_robot` = robot_from_laser · (r cos β, r sin β) with β the centred bearing;
/// `radius_meters` = diameter / 2; `covariance` = J diag(σr², σβ²) Jᵀ with J the Jacobian of that
/// point with respect to (r, β). `robot_from_laser` = (L + a, b, 0).
///
/// Odometry (Guivant & Nebot's model): the encoder speed v_e of the rear wheel H left of the
/// centre line gives the rear-axle-centre speed v = v_e / (1 − tan(α) H / L), and
/// ẋ = v cos φ, ẏ = v sin φ, φ̇ = v tan(α) / L for steering α (left positive). Each aa3_dr
/// sample's speed and steering hold until the next sample, and each 25 ms step is integrated
/// exactly (an arc of constant curvature); the last step is cut at the frame time. The odometry
/// frame is the robot at the first sample; frames before it get the identity (the car is parked
/// there), frames after the last sample extrapolate with its speed and steering.
///
/// Malformed lines throw InputError naming the file and line: a wrong field count, a non-number,
/// NaN or infinity, a non-integer millisecond, a measurement time off the millisecond grid, a
/// range <= 0, a bearing outside [0, π], a negative diameter, a steering at or beyond ±π/2 or one
/// with 1 − tan(α) H / L <= 0 (no finite centre speed). A dead-reckoning time that does not
/// increase, and a measurement time earlier than the previous one, throw too. A missing,
/// unreadable, corrupt or empty file is an InputError (line 0 when about the whole file).
class VictoriaParkReader : public FrameSource {
 public:
  /// `folder` holds original_mat/ and derived/. Reads the first lines of the files (to find the
  /// time offset); throws InputError on them, std::invalid_argument on invalid options.
  explicit VictoriaParkReader(std::string folder, VictoriaParkReaderOptions options = {});
  ~VictoriaParkReader() override;
  VictoriaParkReader(const VictoriaParkReader&) = delete;
  VictoriaParkReader& operator=(const VictoriaParkReader&) = delete;

  bool Next(Frame& frame) override;

  const std::string& folder() const { return folder_; }
  const VictoriaParkStats& stats() const { return stats_; }
  /// The laser mounting every frame carries: (L + a, b, 0).
  Pose2 robot_from_laser() const;

 private:
  class Impl;
  std::string folder_;
  const VictoriaParkReaderOptions options_;
  VictoriaParkStats stats_;
  std::unique_ptr<Impl> impl_;
};

/// One fix of the Victoria Park GPS (aa3_gpsx): local metric coordinates, x = Lo_m (east-ish),
/// y = La_m (north-ish). The antenna sits at the laser (car.bmp).
struct VictoriaParkGpsFix {
  std::string timestamp;  ///< aa3 milliseconds / 1000 with three decimals, as frames are stamped
  double time_seconds = 0.0;
  Eigen::Vector2d position_meters = Eigen::Vector2d::Zero();
};

/// Reads `original_mat/aa3_gpsx.txt.gz` (gzip or plain text): `timeGps_ms Lo_m La_m` per line,
/// '#' and blank lines skipped. Fixes are returned as recorded, jumps and all (the unit failed at
/// times). Throws InputError with file and line on a malformed line (wrong field count, not a
/// number, not finite, a non-integer millisecond) and on a time that does not increase, and with
/// line 0 on a file that cannot be read or holds no fix.
std::vector<VictoriaParkGpsFix> ReadVictoriaParkGps(const std::string& path);

}  // namespace raslam::io
