#pragma once

#include <cmath>
#include <cstddef>
#include <deque>
#include <limits>
#include <memory>
#include <optional>
#include <utility>

#include <Eigen/Core>

#include "raslam/core/frame.hpp"
#include "raslam/core/pose2.hpp"
#include "raslam/registration/icp_scan_matcher.hpp"
#include "raslam/registration/local_submap.hpp"
#include "raslam/registration/motion.hpp"
#include "raslam/registration/odometry_calibration.hpp"

namespace raslam::registration {

/// Odometry readings no robot could produce. An increment faster than this over its interval
/// (the interval counted as at least min_interval_seconds, as stamps jitter) is a jump. The
/// defaults pass a car at 6.5 m/s and flag a reading that moves by more than 4 m or turns by
/// more than 1.26 rad in a 0.2 s frame.
struct OdometryGateOptions {
  double max_speed_meters_per_second = 20.0;
  double max_turn_rate_radians_per_second = 2.0 * M_PI;
  double min_interval_seconds = 0.2;
};

/// Throws std::invalid_argument naming the offending field.
void Validate(const OdometryGateOptions& options);

/// The odometry increment since the previous reading, with its noise model. A non-finite reading
/// is ignored; an increment the gate rejects is dropped, and the next increment starts from the
/// new reading (the odometry frame was reset or moved).
class OdometryGate {
 public:
  OdometryGate(const OdometryNoiseOptions& noise, const OdometryGateOptions& gate);

  /// Writes frame.odometry_increment and frame.odometry_fault from frame.odom_from_robot (which
  /// it clears when not finite); a frame without a reading passes untouched.
  void Read(Frame& frame);

 private:
  const OdometryNoiseOptions noise_;
  const OdometryGateOptions gate_;
  std::optional<Pose2> previous_odom_from_robot_;
  double previous_time_seconds_ = 0.0;
};

/// How the motion of a frame is estimated from its scan, its odometry and the recent motion.
struct ScanMatchOptions {
  IcpOptions icp;
  /// Fuse an accepted match with the odometry increment by information addition.
  bool fuse_odometry = true;
  /// Without odometry, fuse an accepted match with the constant-velocity prediction the same
  /// way: in a corridor the match is unconstrained along the axis and the motion model holds it.
  bool fuse_prediction = true;
  /// Standard deviation of the constant-velocity prediction used without odometry, per second
  /// since the previous frame. Loose, so that where the scan constrains the motion poorly (a
  /// round hall leaves the heading free) the prediction does not carry a turn on.
  double prediction_translation_stddev_meters_per_second = 1.0;
  double prediction_rotation_stddev_radians_per_second = 1.0;
  /// The constant-velocity prediction is the mean motion per frame over this many recent
  /// frames, between their final poses. Per frame, not per second: the stamps of regular sweeps
  /// jitter, so a velocity per second, or one interval alone, makes a noisy prediction. At least 1.
  std::size_t velocity_window_frames = 5;
  /// Without odometry, a frame more than this after the previous one follows a gap in the log
  /// in which the heading may have changed by any amount (seconds).
  double gap_seconds = 1.0;
  /// After a gap the scan is also matched from headings this far apart around the prediction,
  /// up to twice the prediction's heading deviation over the gap (at most π) (radians; 0 = off).
  double gap_search_step_radians = 0.25;
  /// Of the accepted matches (the plain one and the heading candidates) whose inlier fraction is
  /// within this of the best, the one nearest the predicted heading wins (a fraction).
  double gap_search_min_gain = 0.05;
  /// An accepted match whose translation standard deviation along its weakest direction is above
  /// this is marked degenerate in MatchSummary (metres; typical matches are near 0.01).
  double degenerate_stddev_meters = 0.1;
  /// With odometry, a match is also degenerate when the standard deviation along its weakest
  /// direction is more than this many times that along its strongest (0 = off). The Hessian's
  /// information along a bare corridor's axis comes from the noise of the wall normals and
  /// grows with the number of points, so a dense scan claims centimetres along the axis of a
  /// corridor it cannot measure. Without odometry the weak match stays: the constant-velocity
  /// prediction is the only other source along the axis.
  double degenerate_anisotropy = 10.0;
  /// With odometry, a match whose squared Mahalanobis distance from the odometry increment
  /// (their covariances summed) is above this disagrees with it (0 = always fuse; 16.3 is the
  /// 99.9 % point of χ² with 3 degrees of freedom). When fewer than max_discriminating_fraction
  /// of the match's points tell the two apart (their distance to the submap's lines grows by
  /// more than half the translation between them, and at least disagreement_margin_meters),
  /// those points lie within moving_object_max_extent_meters of each other (twice the 80th
  /// percentile of their distances from their median: one person, not the door jambs and
  /// walls of a real correction), and another such frame came within
  /// moving_object_memory_seconds, something in view moves with the robot: the match is not
  /// accepted, the odometry carries the frame, and (with hold_degenerate_axis) the map
  /// correction keeps its pose along the disagreement. The first such frame is fused as before,
  /// since it may be a correction the odometry missed.
  double odometry_disagreement_chi2 = 16.3;
  double max_discriminating_fraction = 0.5;
  double disagreement_margin_meters = 0.02;
  double moving_object_memory_seconds = 1.0;
  double moving_object_max_extent_meters = 1.0;
  /// Without odometry: an accepted match whose increment lies beyond this squared Mahalanobis
  /// distance (3 dof, the match's and the constant-velocity prediction's covariances) from the
  /// prediction is matched again from the prediction with the fine gate alone
  /// (IcpScanMatcher::MatchNear); if that match is accepted and within the distance, it is taken.
  /// The coarse gate can carry a scan onto a repeated structure beside the true pose. 0 = off.
  double prediction_disagreement_chi2 = 30.0;
  /// With odometry, a degenerate match says nothing along its weak direction: its variance
  /// there becomes icp.covariance_scale (m²) before the fusion, so the odometry carries the
  /// motion along it, and MatchSummary::degenerate_direction_map tells the map correction to
  /// keep the registered pose along it (a likelihood field scores a point by its distance to
  /// the nearest occupied cell, not to the wall's line, so in a bare corridor it pulls the
  /// points that extend the mapped walls back onto their ends). Without odometry only where the
  /// matcher kept the constant-velocity guess along the axis
  /// (IcpOptions::weak_axis_keeps_guess_anisotropy, MatchResult::guess_kept_along): the
  /// prediction is then the only other source along it.
  bool hold_degenerate_axis = true;
  /// The odometry's scale errors and heading drift, estimated from the frames whose match is
  /// well constrained and taken out of every odometry increment before it is used.
  OdometryCalibrationOptions odometry_calibration;
  /// False: a frame with an odometry increment takes it as its motion without matching the scan
  /// (MotionSource::kOdometry), for a caller whose map correction fixes every scan anyway.
  bool match_with_odometry = true;
  /// False: nothing after the motion estimate corrects the pose against a map. The
  /// moving-object check (odometry_disagreement_chi2) is then off, since the odometry alone
  /// would carry the frame uncorrected.
  bool map_corrects_the_pose = true;
};

/// Throws std::invalid_argument naming the offending field.
void Validate(const ScanMatchOptions& options);

/// DESIGN step 2, the whole relative motion u_k of a frame: the odometry gate and calibration,
/// the prediction (the odometry increment, or without odometry the constant velocity of the
/// recent frames), ICP of the frame's points against the local submap from the prediction, the
/// heading search after a gap in the log, the check of a match far from the prediction, the
/// degeneracy test and the fusion of the match with the prediction by information addition.
/// On a failed match the prediction stands. Not thread-safe; frames in order.
class MotionEstimator {
 public:
  /// `submap`: the scans matched against; read here, updated by the caller. Throws
  /// std::invalid_argument naming an offending option, or for a null submap.
  MotionEstimator(const ScanMatchOptions& options, const OdometryNoiseOptions& odometry_noise,
                  const OdometryGateOptions& odometry_gate, std::shared_ptr<const LocalSubmap> submap);

  /// Reads frame.points_robot, odom_from_robot, previous_map_from_robot, the times and
  /// previous_belief_reset / previous_belief_moved. Writes frame.odometry_increment (calibrated)
  /// and odometry_fault, frame.increment, motion_source, match, and a first
  /// frame.map_from_robot = previous posterior ⊕ u_k. A first frame (no previous posterior) gets
  /// MotionSource::kNone and the identity.
  void Estimate(Frame& frame);

 private:
  /// The previous frame's final pose joins the velocity window (moved by a loop correction,
  /// cleared after a gap or a relocalization).
  void UpdateVelocityWindow(const Frame& frame, const Pose2& prior);
  PoseGaussian Predict(const Frame& frame) const;
  /// ICP from the prediction, with the gap search and the prediction check.
  MatchResult MatchScan(const Frame& frame, const IcpScanMatcher::Cloud::ConstPtr& source, const Pose2& prior,
                        const PoseGaussian& prediction);
  /// Across a gap without odometry: matches from headings around the prediction too and
  /// returns the accepted match nearest the predicted heading among the best.
  MatchResult SearchHeadingsAfterGap(const IcpScanMatcher::Cloud::ConstPtr& source, const Pose2& predicted,
                                     const PoseGaussian& prediction, MatchResult plain);
  /// Without odometry (ScanMatchOptions::prediction_disagreement_chi2): replaces an accepted
  /// `match` far outside the constant-velocity prediction by a match from the prediction with the
  /// fine gate alone, when that one is accepted and agrees with the prediction.
  void KeepNearThePrediction(const Frame& frame, const IcpScanMatcher::Cloud::ConstPtr& source, const Pose2& prior,
                             const PoseGaussian& prediction, MatchResult* match);
  /// An accepted match: degeneracy, the moving-object check, then the fusion into
  /// frame.increment. Returns whether the frame is well matched for the odometry calibration.
  bool TakeMatch(Frame& frame, const IcpScanMatcher::Cloud& source, const Pose2& prior, const PoseGaussian& prediction,
                 bool has_odometry_reading, MatchResult* result);
  /// With odometry: the match disagrees with the odometry, only a few of its points in one
  /// place tell the two apart, and it is the second such frame within
  /// moving_object_memory_seconds. Then the direction of the disagreement (a unit vector in the
  /// map frame; zero when they differ only in heading), else nullopt.
  std::optional<Eigen::Vector2d> MovesWithTheRobot(const Frame& frame, const IcpScanMatcher::Cloud& source,
                                                   const Pose2& match_map_pose, const PoseGaussian& matched,
                                                   const Pose2& prior);

  const ScanMatchOptions options_;
  OdometryGate odometry_gate_;
  std::shared_ptr<const LocalSubmap> submap_;
  IcpScanMatcher matcher_;
  OdometryCalibration calibration_;
  std::size_t matcher_target_version_ = 0;
  /// Final poses of the recent frames with their times, oldest first: the velocity window.
  std::deque<std::pair<double, Pose2>> recent_poses_;
  double last_disagreement_seconds_ = -std::numeric_limits<double>::infinity();
};

}  // namespace raslam::registration
