#pragma once

#include <deque>
#include <limits>
#include <map>
#include <memory>
#include <utility>
#include <optional>

#include "raslam/core/stage.hpp"
#include "raslam/features/tree_extractor.hpp"
#include "raslam/gpf/feature_likelihood_term.hpp"
#include "raslam/gpf/gaussian_particle_filter.hpp"
#include "raslam/gpf/grid_likelihood_term.hpp"
#include "raslam/grid/likelihood_field_matcher.hpp"
#include "raslam/grid/occupancy_grid.hpp"
#include "raslam/loop_closure/loop_closer.hpp"
#include "raslam/ramf/feature_map.hpp"
#include "raslam/registration/icp_scan_matcher.hpp"
#include "raslam/registration/local_submap.hpp"
#include "raslam/registration/motion.hpp"
#include "raslam/registration/odometry_calibration.hpp"
#include "raslam/relocalization/global_localizer.hpp"

namespace raslam::pipeline {

struct PreprocessOptions {
  double min_range_meters = 0.1;   ///< closer returns (the robot itself, dust) are dropped
  double max_range_meters = 40.0;  ///< farther returns are dropped (also every no-return reading)
};

/// DESIGN step 1: valid returns of the scan as points in the robot frame (mounting applied).
class PreprocessStage : public Stage {
 public:
  explicit PreprocessStage(const PreprocessOptions& options);

 protected:
  void ProcessFrame(Frame& frame) override;

 private:
  const PreprocessOptions options_;
};

/// Odometry readings no robot could produce. An increment faster than this over its interval
/// (the interval counted as at least min_interval_seconds, as stamps jitter) is a jump. The
/// defaults pass a car (Victoria Park's reaches 6.5 m/s) and flag a reading that moves by more
/// than 4 m or turns by more than 1.26 rad in a 0.2 s frame.
struct OdometryGateOptions {
  double max_speed_meters_per_second = 20.0;
  double max_turn_rate_radians_per_second = 2.0 * M_PI;
  double min_interval_seconds = 0.2;
};

/// The odometry increment since the previous frame, with its noise model. Frames without
/// odometry pass through untouched. A non-finite reading is ignored; an increment the gate
/// rejects is dropped, and the next increment starts from the new reading (the odometry frame
/// was reset or moved). Both are marked in Frame::odometry_fault.
class OdometryStage : public Stage {
 public:
  OdometryStage(const registration::OdometryNoiseOptions& noise, const OdometryGateOptions& gate = {});

 protected:
  void ProcessFrame(Frame& frame) override;

 private:
  const registration::OdometryNoiseOptions noise_;
  const OdometryGateOptions gate_;
  std::optional<Pose2> previous_odom_from_robot_;
  double previous_time_seconds_ = 0.0;
};

struct ScanMatchOptions {
  registration::IcpOptions icp;
  /// Fuse an accepted match with the odometry increment by information addition.
  bool fuse_odometry = true;
  /// Without odometry, fuse an accepted match with the constant-velocity prediction the same
  /// way: in a corridor the match is unconstrained along the axis and the motion model holds it.
  bool fuse_prediction = true;
  /// Standard deviation of the constant-velocity prediction used without odometry, per second
  /// since the previous frame. Loose, so that where the scan constrains the motion poorly (ACES's
  /// round hall leaves the heading free) the prediction does not carry a turn on: at 0.5 the
  /// heading slipped 0.07 rad there after the 3 s gap.
  double prediction_translation_stddev_meters_per_second = 1.0;
  double prediction_rotation_stddev_radians_per_second = 1.0;
  /// The constant-velocity prediction is the mean motion per frame over this many recent
  /// frames, between their final poses. Per frame, not per second: the stamps of regular sweeps
  /// jitter (Intel: 0.001 s to 0.7 s apart; ACES alternates 0.08 s and 0.16 s), so a velocity
  /// per second, or one interval alone, makes a noisy prediction. At least 1.
  std::size_t velocity_window_frames = 5;
  /// Without odometry, a frame more than this after the previous one follows a gap in the log
  /// (ACES has a 3 s one in a turn) in which the heading may have changed by any amount (seconds).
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
  /// grows with the number of points: a 361-beam scan claimed 2-3 cm along the axis of an 80 m
  /// corridor, and fusing that with the odometry made the corridor 15 % short. Without
  /// odometry the weak match stays: the constant-velocity prediction, the only other source
  /// along the axis, took ACES from 0.037 m to 0.206 m.
  double degenerate_anisotropy = 10.0;
  /// With odometry, a match whose squared Mahalanobis distance from the odometry increment
  /// (their covariances summed) is above this disagrees with it (0 = always fuse; 16.3 is the
  /// 99.9 % point of χ² with 3 degrees of freedom). When fewer than max_discriminating_fraction
  /// of the match's points tell the two apart (their distance to the submap's lines grows by
  /// more than half the translation between them, and at least disagreement_margin_meters),
  /// those points lie within moving_object_max_extent_meters of each other (twice the 80th
  /// percentile of their distances from their median: one person, not the door jambs and
  /// walls of a real correction), and another such frame came within
  /// moving_object_memory_seconds, something in view moves
  /// with the robot: the match is not accepted, the odometry carries the frame, and (with
  /// hold_degenerate_axis) the GPF keeps its pose along the disagreement. People walking ahead
  /// in a simulated 80 m corridor held the match still and made the corridor 22 % short; the
  /// first such frame is fused as before, since it may be a correction the odometry missed.
  /// The memory, fraction and extent were chosen on the simulated family (BENCHMARKS.md, issue
  /// 15 third part); ACES raslam fires it on 4 of 7374 scans.
  double odometry_disagreement_chi2 = 16.3;
  double max_discriminating_fraction = 0.5;
  double disagreement_margin_meters = 0.02;
  double moving_object_memory_seconds = 1.0;
  double moving_object_max_extent_meters = 1.0;
  /// Without odometry: an accepted match whose increment lies beyond this squared Mahalanobis
  /// distance (3 dof, the match's and the constant-velocity prediction's covariances) from the
  /// prediction is matched again from the prediction with the fine gate alone
  /// (IcpScanMatcher::MatchNear); if that match is accepted and within the distance, it is taken.
  /// The coarse gate (1 m) can carry a scan onto a repeated structure beside the true pose: a
  /// simulated campus driven at 1 m/s jumped 0.8 m forward in one frame at 10 Hz, and back 0.7 s
  /// later. Chosen on the simulated family (16.3, the 0.1 % point, was worse than off on six
  /// office rows, and 50 let a campus's jump through again): BENCHMARKS.md, issue 15 seventh
  /// part. 0 = off.
  double prediction_disagreement_chi2 = 30.0;
  /// With odometry, a degenerate match says nothing along its weak direction: its variance
  /// there becomes icp.covariance_scale (m²) before the fusion, so the odometry carries the
  /// motion along it, and the GPF keeps the registered pose along it. A likelihood field
  /// scores a point by its distance to the nearest occupied cell, not to the wall's line, so in
  /// a bare corridor it pulls the points that extend the mapped walls back onto their ends: a
  /// simulated 58 m corridor came out 53 m long in mode raslam (54 m in icp+grid) while ICP
  /// alone (point-to-line) had it right. The scan that cannot see the motion along the axis
  /// does not see it against the grid either. Frames where landmarks were matched are left to
  /// the filter (they can fix the position along the axis); mode icp+grid's grid_refine leaves
  /// such a frame at its registered pose (holding only the axis, ACES icp+grid went from 0.045
  /// to 0.10 m; skipping the refinement, to 0.050 m, while the office went 0.046 -> 0.016 m).
  /// Without odometry only where the matcher kept the constant-velocity guess along the axis
  /// (IcpOptions::weak_axis_keeps_guess_anisotropy, MatchResult::guess_kept_along): the
  /// prediction is then the only other source along it, and with the anisotropy test alone it
  /// was worse (ACES raslam 0.038 -> 0.045 m, a log with dropped scans 13 m off).
  bool hold_degenerate_axis = true;
  /// The odometry's scale errors and heading drift, estimated from the frames whose match is
  /// well constrained and taken out of every odometry increment before it is used.
  registration::OdometryCalibrationOptions odometry_calibration;
  /// False: a frame with an odometry increment takes it as its motion without matching the scan
  /// (MotionSource::kOdometry). Not in the YAML; mode localize sets it from
  /// LocalizeOptions::match_scans_with_odometry, as the saved map corrects every scan anyway.
  bool match_with_odometry = true;
  /// False: no stage after this one corrects the pose against the map (mode icp; the runner
  /// sets it, not the YAML). The moving-object check (odometry_disagreement_chi2) is then off,
  /// since the odometry alone would carry the frame uncorrected: with it on, ACES mode icp with
  /// odometry went 0.067 -> 0.097 m.
  bool map_corrects_the_pose = true;
};

/// DESIGN step 2: the relative motion u_k by ICP against the local submap, starting from the
/// odometry increment or a constant-velocity prediction; on a failed match the prediction
/// stands. Writes frame.increment, frame.motion_source, frame.match and a first
/// frame.map_from_robot = previous posterior ⊕ u_k.
class ScanMatchStage : public Stage {
 public:
  ScanMatchStage(const ScanMatchOptions& options,
                 std::shared_ptr<const registration::LocalSubmap> submap);

 protected:
  void CheckInputs(const Frame& frame) const override;
  void ProcessFrame(Frame& frame) override;

 private:
  PoseGaussian Predict(const Frame& frame) const;
  /// With odometry: the match disagrees with the odometry, only a few of its points in one
  /// place tell the two apart, and it is the second such frame within
  /// moving_object_memory_seconds. Then the direction of the disagreement (a unit vector in the
  /// map frame; zero when they differ only in heading), else nullopt.
  std::optional<Eigen::Vector2d> MovesWithTheRobot(const Frame& frame,
                                                   const registration::IcpScanMatcher::Cloud& source,
                                                   const Pose2& match_map_pose, const PoseGaussian& matched,
                                                   const Pose2& prior);
  /// Without odometry (ScanMatchOptions::prediction_disagreement_chi2): replaces an accepted
  /// `match` far outside the constant-velocity prediction by a match from the prediction with the
  /// fine gate alone, when that one is accepted and agrees with the prediction.
  void KeepNearThePrediction(const Frame& frame, const registration::IcpScanMatcher::Cloud::ConstPtr& source,
                             const Pose2& prior, const PoseGaussian& prediction, registration::MatchResult* match);

  const ScanMatchOptions options_;
  std::shared_ptr<const registration::LocalSubmap> submap_;
  registration::IcpScanMatcher matcher_;
  registration::OdometryCalibration calibration_;
  std::size_t matcher_target_version_ = 0;
  /// Final poses of the recent frames with their times, oldest first: the velocity window.
  std::deque<std::pair<double, Pose2>> recent_poses_;
  double last_disagreement_seconds_ = -std::numeric_limits<double>::infinity();
};

/// Offers the scan to the local submap at the frame's final pose. Runs last.
class SubmapUpdateStage : public Stage {
 public:
  explicit SubmapUpdateStage(std::shared_ptr<registration::LocalSubmap> submap);

 protected:
  void ProcessFrame(Frame& frame) override;

 private:
  std::shared_ptr<registration::LocalSubmap> submap_;
};

struct FeatureExtractionOptions {
  /// Extract tree trunks from raw scans (mode raslam). Inputs that bring their own detections
  /// (Victoria Park) are used as they come either way. On the simulated park the feature term
  /// cuts the relation error by 8-20 % against the grid alone (three noise draws, with and
  /// without odometry); indoors it finds pillars, door frames and furniture legs (about 70 on
  /// ACES, 55 on Intel) and changes the error little (BENCHMARKS.md).
  bool enabled = true;
  features::TreeExtractorOptions extractor;
};

/// DESIGN step 5's front end: the trunks of the frame's raw scan, moved into the robot frame
/// (laser mounting applied to the centres and their covariances), into frame.features. A frame
/// without raw ranges keeps the features its source gave it.
class FeatureExtractionStage : public Stage {
 public:
  explicit FeatureExtractionStage(const FeatureExtractionOptions& options);

 protected:
  void ProcessFrame(Frame& frame) override;

 private:
  const FeatureExtractionOptions options_;
  features::TreeExtractor extractor_;
};

struct MovingObjectFilterOptions {
  bool enabled = false;
  /// A point is on a moving object when its cell and every cell within `margin_cells` of it
  /// has an occupancy probability at or below this: space the map has seen free many times
  /// (from the 0.5 of an unknown cell, each miss of the default grid multiplies the odds by
  /// 2/3; four more misses than hits reach 0.165). In (0, 0.5).
  double max_free_probability = 0.2;
  /// Cells around the point's cell that must be free as well, so that a point on a wall with a
  /// small pose error is never dropped (cells).
  int margin_cells = 2;
  /// The filter acts only after this many scans are in the map (the first ones see nothing free).
  std::size_t min_scans_in_map = 10;
};

/// DESIGN step 1's optional part, after registration (it needs the pose): drops the points that
/// fall in space the map has seen free many times (people walking through) from the frame's
/// points, and marks their beams so that the grid update skips them.
class MovingObjectFilterStage : public Stage {
 public:
  MovingObjectFilterStage(std::shared_ptr<const grid::OccupancyGrid> grid,
                          const MovingObjectFilterOptions& options);

 protected:
  void ProcessFrame(Frame& frame) override;

 private:
  std::shared_ptr<const grid::OccupancyGrid> grid_;
  const MovingObjectFilterOptions options_;
  double max_log_odds_;
};

/// Mode icp+grid (DESIGN step 4 as a correction): refines the registered pose against the
/// occupancy grid's likelihood field; an unaccepted refinement leaves the pose as it was.
class GridRefineStage : public Stage {
 public:
  GridRefineStage(std::shared_ptr<const grid::OccupancyGrid> grid,
                  const grid::LikelihoodFieldMatcherOptions& options);

 protected:
  void ProcessFrame(Frame& frame) override;

 private:
  std::shared_ptr<const grid::OccupancyGrid> grid_;
  grid::LikelihoodFieldMatcher matcher_;
};

/// The Gauss-Newton search for the particle filter's proposal (grid::LikelihoodFieldMatcher):
/// it scores the scan with the grid term's sigma_meters and huber_meters, so that it finds the
/// mode of the posterior the weights describe; these are its own limits.
struct ProposalSearchOptions {
  int max_iterations = 10;
  /// Fewer usable points and the search is not attempted.
  std::size_t min_points = 20;
  /// A search that moves the pose farther than this from the start is rejected (metres, radians).
  double max_correction_meters = 0.3;
  double max_correction_radians = 0.1;
};

struct LocalizationOptions {
  gpf::GaussianParticleFilterOptions filter;
  gpf::GridLikelihoodOptions grid_term;
  ProposalSearchOptions proposal;
  /// After the filter, refine the posterior mean against the likelihood field (DESIGN step 3:
  /// "a final local refinement of the mean against the grid is allowed and must be measured").
  bool refine_mean = false;
  grid::LikelihoodFieldMatcherOptions refine;
};

/// Mode raslam (DESIGN step 3): the Gaussian particle filter. Prior: the previous posterior
/// composed with u_k by sampling; proposal: the mode of prior × likelihood with the inverse
/// Hessian (first prior × grid by Gauss-Newton from the registered pose; then the features,
/// associated at that mode and its covariance, by an iterated EKF update of it), or the
/// registered pose with u_k's covariance when neither applies; weights: the grid's endpoint
/// likelihood and the features' innovations, each feature's centre conditioned on its
/// landmark's radius (ramf::FeatureMap::AsObservationOf). Either the grid or the feature map
/// may be null (no raw scans; no features). Writes frame.map_from_robot = N(x̂_k, P_k) and
/// frame.feature_associations.
class GpfStage : public Stage {
 public:
  /// `extra_terms`: a program's own measurement models (Plugins::likelihood_terms), weighed
  /// after the grid and the features on every frame; a term without a measurement for the frame
  /// returns the same value for every pose.
  GpfStage(std::shared_ptr<const grid::OccupancyGrid> grid,
           std::shared_ptr<const ramf::FeatureMap> features, const LocalizationOptions& options,
           std::vector<std::shared_ptr<const gpf::LikelihoodTerm>> extra_terms = {});

 protected:
  void ProcessFrame(Frame& frame) override;

 private:
  std::shared_ptr<const grid::OccupancyGrid> grid_;
  std::shared_ptr<const ramf::FeatureMap> features_;
  const LocalizationOptions options_;
  gpf::GaussianParticleFilter filter_;
  std::unique_ptr<gpf::GridLikelihoodTerm> grid_term_;
  gpf::FeatureLikelihoodTerm feature_term_;
  grid::LikelihoodFieldMatcher proposer_;
  grid::LikelihoodFieldMatcher refiner_;
  std::vector<std::shared_ptr<const gpf::LikelihoodTerm>> extra_terms_;
};

struct RelocalizationOptions {
  /// A tracked belief is lost when the scan's agreement with the map at it
  /// (relocalization::MapAgreement, at global.inlier_distance_meters) stays below this ...
  double lost_agreement = 0.3;
  /// ... for this long (seconds of the input's time).
  double lost_after_seconds = 2.0;
  /// The uncertainty of a start pose given by the caller (metres, radians).
  double start_stddev_meters = 0.2;
  double start_stddev_radians = 0.1;
  relocalization::GlobalLocalizerOptions global;
};

/// Mode localize, after the particle filter: keeps the belief on a saved map that does not
/// change. The first frame starts from the caller's start pose (refined against the map), or,
/// without one, the pose is lost. While tracking, a scan that stays out of agreement with the map
/// (lost_agreement, lost_after_seconds) loses the pose. While lost, the frame's belief is dead
/// reckoning and relocalization::GlobalLocalizer searches the map; when it accepts a pose, the
/// belief is replaced by it (frame.belief_reset) and the local submap moved along. Writes
/// frame.localization and frame.map_agreement.
class RelocalizationStage : public Stage {
 public:
  /// `start`: the first frame's map_from_robot, or none to search the whole map.
  RelocalizationStage(std::shared_ptr<const grid::OccupancyGrid> grid,
                      std::shared_ptr<registration::LocalSubmap> submap, const RelocalizationOptions& options,
                      std::optional<Pose2> start);

  const relocalization::GlobalLocalizer& localizer() const { return localizer_; }

 protected:
  void ProcessFrame(Frame& frame) override;

 private:
  /// Replaces the frame's belief with `found` and moves the submap the same way.
  void Reset(Frame& frame, const PoseGaussian& found);

  std::shared_ptr<const grid::OccupancyGrid> grid_;
  std::shared_ptr<registration::LocalSubmap> submap_;
  const RelocalizationOptions options_;
  const std::optional<Pose2> start_;
  relocalization::GlobalLocalizer localizer_;
  grid::LikelihoodFieldMatcher start_refiner_;
  bool tracking_ = false;
  std::optional<double> disagreeing_since_seconds_;
};

/// DESIGN step 5: updates the feature map (RAMF) with the frame's features at its final pose.
class FeatureMapUpdateStage : public Stage {
 public:
  explicit FeatureMapUpdateStage(std::shared_ptr<ramf::FeatureMap> features);

 protected:
  void ProcessFrame(Frame& frame) override;

 private:
  std::shared_ptr<ramf::FeatureMap> features_;
};

/// DESIGN step 4: inserts the scan into the occupancy grid at the frame's final pose.
class GridUpdateStage : public Stage {
 public:
  explicit GridUpdateStage(std::shared_ptr<grid::OccupancyGrid> grid);

 protected:
  void ProcessFrame(Frame& frame) override;

 private:
  std::shared_ptr<grid::OccupancyGrid> grid_;
};

/// DESIGN step 6: hands the frame at its final pose to the loop closer. After an optimization
/// it moves what the pipeline keeps in the map frame onto the optimized graph: the frame's own
/// belief and the scan matcher's local submap (by the current keyframe's correction), each
/// landmark (by the correction of the keyframe it was last seen from; then the RAMF fusion) and
/// the occupancy grid (rebuilt from the keyframes' scans at their corrected poses, not from
/// every scan). Grid and feature map may be null.
class LoopClosureStage : public Stage {
 public:
  LoopClosureStage(std::shared_ptr<loop_closure::LoopCloser> closer,
                   std::shared_ptr<grid::OccupancyGrid> grid, std::shared_ptr<ramf::FeatureMap> features,
                   std::shared_ptr<registration::LocalSubmap> submap);

 protected:
  void ProcessFrame(Frame& frame) override;

 private:
  struct LandmarkAnchor {
    std::size_t times_seen = 0;
    std::size_t keyframe = 0;
  };
  std::shared_ptr<loop_closure::LoopCloser> closer_;
  std::shared_ptr<grid::OccupancyGrid> grid_;
  std::shared_ptr<ramf::FeatureMap> features_;
  std::shared_ptr<registration::LocalSubmap> submap_;
  std::map<long, LandmarkAnchor> landmark_anchors_;  ///< by landmark id
};

}  // namespace raslam::pipeline
