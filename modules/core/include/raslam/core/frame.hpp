#pragma once

#include <cstddef>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/StdVector>

#include "raslam/core/pose2.hpp"

namespace raslam {

/// One planar laser sweep as recorded: beam i points at angle_min + i * angle_increment in the
/// laser frame (x forward, y left). A reading at or beyond `no_return_range_meters` means that beam
/// saw nothing; it is never an obstacle.
struct LaserScan {
  double angle_min_radians = 0.0;
  double angle_increment_radians = 0.0;
  double no_return_range_meters = 0.0;
  std::vector<float> ranges_meters;
};

/// How the relative motion of a frame was obtained.
enum class MotionSource {
  kNone,            ///< first frame: nothing to be relative to
  kScanMatch,       ///< scan matching alone
  kScanMatchFused,  ///< scan matching fused with odometry, or without it with the constant-velocity prediction
                    ///< (information addition)
  kPrediction,      ///< the match failed; the prediction (odometry or constant velocity) stands
  kOdometry,        ///< odometry alone, not matched by choice (ScanMatchOptions::match_with_odometry)
};

/// What the odometry stage made of a frame's odometry reading.
enum class OdometryFault {
  kNone,       ///< used, or absent
  kNonFinite,  ///< NaN or infinite: ignored, the frame is treated as one without odometry
  kJump,       ///< faster than a robot drives (a reset or a kidnap of the odometry frame): ignored
};

/// What registration said about this frame. Failure is an expected outcome, not an error.
struct MatchSummary {
  bool attempted = false;
  bool accepted = false;
  std::string failure;  ///< empty when accepted; otherwise why the match was rejected
  int iterations = 0;
  double fitness_square_meters = 0.0;  ///< mean squared distance of matched points
  std::size_t correspondences = 0;
  /// Accepted, but the scan barely constrains one direction of the translation (a bare
  /// corridor's axis): the prediction carries the motion along it.
  bool degenerate = false;
  /// With odometry: the match followed something that moves with the robot and was not taken
  /// (ScanMatchOptions::odometry_disagreement_chi2).
  bool moving_with_the_robot = false;
  /// When degenerate with odometry (ScanMatchOptions::hold_degenerate_axis): that direction, a
  /// unit vector in the map frame, along which the GPF keeps the registered pose; when the match
  /// moved with something (moving_with_the_robot), the direction of its disagreement with the
  /// odometry; else zero.
  Eigen::Vector2d degenerate_direction_map = Eigen::Vector2d::Zero();
};

/// One point feature (a tree trunk, a pole, a column) seen in a scan, in the robot frame.
struct FeatureObservation {
  Eigen::Vector2d center_robot = Eigen::Vector2d::Zero();  ///< trunk centre, metres
  double range_meters = 0.0;                               ///< from the laser to the centre
  double bearing_radians = 0.0;  ///< of the centre in the laser frame, 0 = straight ahead, left positive
  double radius_meters = 0.0;
  /// Covariance of center_robot (m²), from the range and bearing noise of the detection.
  Eigen::Matrix2d covariance = Eigen::Matrix2d::Identity();
  /// Variance of radius_meters (m²); 0 when the source gives none (then the radius is not used
  /// to sharpen the centre).
  double radius_variance = 0.0;
  /// Covariance of center_robot with radius_meters (m²). A circle fitted to the near side of a
  /// trunk trades radius against the centre's range: a smaller circle sits nearer the laser.
  Eigen::Vector2d center_radius_covariance = Eigen::Vector2d::Zero();
};

/// The observation `o` of a circle whose radius is known to be `radius_meters` with variance
/// `radius_variance`: the centre conditioned on the radius (a Gaussian on centre and radius),
///   c' = c + k (r − ρ),  Σ' = Σ − k Σ_cρᵀ,  k = Σ_cρ / (σ_ρ² + var(r)),
/// which to first order is the fit with the radius fixed. `o` unchanged when it carries no
/// radius variance.
FeatureObservation GivenRadius(const FeatureObservation& o, double radius_meters, double radius_variance);

/// What the map-based correction (grid refinement or the particle filter) did with this frame.
struct CorrectionSummary {
  bool attempted = false;
  /// The scan matched the map: the grid refinement's correction or the particle filter's
  /// proposal came from it.
  bool map_matched = false;
  std::string failure;  ///< why the map did not match, when attempted and not matched
  /// With the particle filter: its effective sample size (N for even weights) and whether
  /// it fell below the filter's threshold.
  double effective_sample_size = 0.0;
  bool low_effective_sample_size = false;
};

/// Where the frame's pose stands against a saved map that is not being changed.
enum class MapLocalization {
  kOff,       ///< no saved map to localize against (the map is being built)
  kTracking,  ///< the belief follows the map
  kLost,      ///< the pose in the map is not known (not yet found, or lost): dead reckoning
  kFound,     ///< found globally at this frame: the belief was replaced (relocalization)
};

/// Everything known about one scan as it moves through the pipeline. Sources fill the recorded
/// fields; stages fill the estimated ones. Poses are of the robot unless a name says otherwise.
struct Frame {
  // Recorded.
  std::size_t index = 0;      ///< 0-based position in the input sequence
  std::string timestamp;      ///< the log's timestamp text, exactly as written
  double time_seconds = 0.0;  ///< the same timestamp as a number
  LaserScan scan;
  Pose2 robot_from_laser;                ///< laser mounting
  std::optional<Pose2> odom_from_robot;  ///< wheel odometry, absent without odometry

  // Carried from the previous frame by the runner; absent for the first frame.
  std::optional<PoseGaussian> previous_map_from_robot;  ///< the previous frame's posterior
  double previous_time_seconds = 0.0;
  /// The previous frame's belief was replaced rather than moved from its predecessor's
  /// (relocalization): motion models that look back past it restart.
  bool previous_belief_reset = false;
  /// A stage moved the previous frame's belief rigidly after its motion was estimated (loop
  /// closure: map ← correction · map): motion models that keep past poses move them too.
  std::optional<Pose2> previous_belief_moved;

  // Estimated.
  /// Valid scan endpoints in the robot frame (z = 0 plane), after preprocessing.
  std::vector<Eigen::Vector2f, Eigen::aligned_allocator<Eigen::Vector2f>> points_robot;
  /// The beam of scan.ranges_meters each entry of points_robot came from.
  std::vector<std::size_t> point_beams;
  /// Beams whose endpoint a stage judged to be on a moving object: the grid update skips them.
  std::vector<std::size_t> dropped_beams;
  /// Point features of this scan (from a source that detects them, or a feature stage).
  std::vector<FeatureObservation> features;
  /// For each feature, the index of the map landmark it was associated with at the prior pose,
  /// or −1 (new, or none within the gate). Valid until the feature map is updated.
  std::vector<long> feature_associations;
  std::optional<PoseGaussian> odometry_increment;  ///< previous robot -> this robot, from odometry
  OdometryFault odometry_fault = OdometryFault::kNone;
  PoseGaussian increment;  ///< u_k: previous robot -> this robot, as used
  MotionSource motion_source = MotionSource::kNone;
  MatchSummary match;
  CorrectionSummary correction;
  PoseGaussian map_from_robot;  ///< pose belief N(x̂_k, P_k)
  MapLocalization localization = MapLocalization::kOff;
  /// Against a saved map: the fraction of the scan's points within reach of the map's walls at the
  /// final pose (relocalization::MapAgreement); NaN otherwise.
  double map_agreement = std::numeric_limits<double>::quiet_NaN();
  bool belief_reset = false;          ///< a stage replaced the belief (see previous_belief_reset)
  std::optional<Pose2> belief_moved;  ///< a stage moved the belief rigidly (see previous_belief_moved)

  Pose2 map_from_laser() const { return map_from_robot.mean * robot_from_laser; }
};

/// The registered pose of a frame with a previous posterior: previous mean ⊕ u_k, with the
/// uncertainty of u_k alone (the previous pose held fixed), in map coordinates: what the motion
/// estimate says about this pose before the map has a say.
PoseGaussian RegisteredPose(const Frame& frame);

/// A stream of frames (a log reader, a simulator, a PCD sequence).
class FrameSource {
 public:
  virtual ~FrameSource() = default;
  /// Fills `frame` with the next scan and returns true, or returns false at the end.
  /// Throws InputError on malformed input.
  virtual bool Next(Frame& frame) = 0;
};

/// The first `max_frames` frames of another source, then the end (a log cut short: trying
/// options on the start of a long log, the tests' truncated runs). Does not own `source`.
class FirstFrames : public FrameSource {
 public:
  FirstFrames(FrameSource& source, std::size_t max_frames) : source_(source), max_frames_(max_frames) {}
  bool Next(Frame& frame) override {
    if (passed_ == max_frames_ || !source_.Next(frame)) return false;
    ++passed_;
    return true;
  }

 private:
  FrameSource& source_;
  std::size_t max_frames_;
  std::size_t passed_ = 0;
};

}  // namespace raslam
