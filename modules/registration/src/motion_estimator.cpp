#include "raslam/registration/motion_estimator.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "raslam/core/require.hpp"

namespace raslam::registration {

void Validate(const OdometryGateOptions& gate) {
  RequireOption("OdometryGateOptions", gate.max_speed_meters_per_second > 0.0, "max_speed_meters_per_second", "> 0");
  RequireOption("OdometryGateOptions", gate.max_turn_rate_radians_per_second > 0.0, "max_turn_rate_radians_per_second",
                "> 0");
  RequireOption("OdometryGateOptions", gate.min_interval_seconds > 0.0, "min_interval_seconds", "> 0");
}

void Validate(const ScanMatchOptions& options) {
  RequireOption("ScanMatchOptions", options.prediction_translation_stddev_meters_per_second > 0.0,
                "prediction_translation_stddev_meters_per_second", "> 0");
  RequireOption("ScanMatchOptions", options.prediction_rotation_stddev_radians_per_second > 0.0,
                "prediction_rotation_stddev_radians_per_second", "> 0");
  RequireOption("ScanMatchOptions", options.velocity_window_frames >= 1, "velocity_window_frames", ">= 1");
  RequireOption("ScanMatchOptions", options.gap_seconds > 0.0, "gap_seconds", "> 0");
  RequireOption("ScanMatchOptions", options.gap_search_step_radians >= 0.0, "gap_search_step_radians", ">= 0");
  RequireOption("ScanMatchOptions", options.gap_search_min_gain >= 0.0, "gap_search_min_gain", ">= 0");
  RequireOption("ScanMatchOptions", options.degenerate_stddev_meters > 0.0, "degenerate_stddev_meters", "> 0");
  RequireOption("ScanMatchOptions", options.degenerate_anisotropy == 0.0 || options.degenerate_anisotropy >= 1.0,
                "degenerate_anisotropy", "0 or >= 1");
  RequireOption("ScanMatchOptions", options.odometry_disagreement_chi2 >= 0.0, "odometry_disagreement_chi2", ">= 0");
  RequireOption("ScanMatchOptions",
                options.max_discriminating_fraction >= 0.0 && options.max_discriminating_fraction <= 1.0,
                "max_discriminating_fraction", "in [0, 1]");
  RequireOption("ScanMatchOptions", options.disagreement_margin_meters >= 0.0, "disagreement_margin_meters", ">= 0");
  RequireOption("ScanMatchOptions", options.moving_object_memory_seconds >= 0.0, "moving_object_memory_seconds",
                ">= 0");
  RequireOption("ScanMatchOptions", options.moving_object_max_extent_meters >= 0.0, "moving_object_max_extent_meters",
                ">= 0");
}

OdometryGate::OdometryGate(const OdometryNoiseOptions& noise, const OdometryGateOptions& gate)
    : noise_(noise), gate_(gate) {
  registration::Validate(noise);
  Validate(gate);
}

void OdometryGate::Read(Frame& frame) {
  frame.odometry_increment.reset();
  frame.odometry_fault = OdometryFault::kNone;
  if (!frame.odom_from_robot) return;
  if (!frame.odom_from_robot->vector().allFinite()) {
    frame.odom_from_robot.reset();
    frame.odometry_fault = OdometryFault::kNonFinite;
    return;
  }
  if (previous_odom_from_robot_) {
    const Pose2 step = Between(*previous_odom_from_robot_, *frame.odom_from_robot);
    const double interval = std::max(frame.time_seconds - previous_time_seconds_, gate_.min_interval_seconds);
    if (step.translation().norm() > gate_.max_speed_meters_per_second * interval ||
        std::abs(NormalizeAngle(step.theta())) > gate_.max_turn_rate_radians_per_second * interval) {
      frame.odometry_fault = OdometryFault::kJump;
    } else {
      frame.odometry_increment = OdometryIncrement(*previous_odom_from_robot_, *frame.odom_from_robot, noise_);
    }
  }
  previous_odom_from_robot_ = frame.odom_from_robot;
  previous_time_seconds_ = frame.time_seconds;
}

MotionEstimator::MotionEstimator(const ScanMatchOptions& options, const OdometryNoiseOptions& odometry_noise,
                                 const OdometryGateOptions& odometry_gate, std::shared_ptr<const LocalSubmap> submap)
    : options_(options),
      odometry_gate_(odometry_noise, odometry_gate),
      submap_(std::move(submap)),
      matcher_(options.icp),
      calibration_(options.odometry_calibration) {
  if (!submap_) throw std::invalid_argument("MotionEstimator needs a submap");
  Validate(options);
}

namespace {

// A match is the map pose; as an increment from the (fixed) prior its covariance is rotated into
// the previous robot frame.
PoseGaussian IncrementFrom(const Pose2& prior, const MatchResult& match) {
  PoseGaussian increment;
  increment.mean = Between(prior, match.target_from_source);
  Eigen::Matrix3d rotate = Eigen::Matrix3d::Identity();
  rotate.topLeftCorner<2, 2>() = prior.rotation().transpose();
  increment.covariance = rotate * match.covariance * rotate.transpose();
  return increment;
}

void Summarize(const MatchResult& result, MatchSummary* summary) {
  summary->attempted = true;
  summary->accepted = result.accepted;
  summary->failure = result.failure;
  summary->iterations = result.iterations;
  summary->fitness_square_meters = result.fitness_square_meters;
  summary->correspondences = result.correspondences;
}

}  // namespace

void MotionEstimator::Estimate(Frame& frame) {
  odometry_gate_.Read(frame);
  frame.match = MatchSummary{};
  if (!frame.previous_map_from_robot) {
    frame.motion_source = MotionSource::kNone;
    frame.increment = PoseGaussian{};
    frame.map_from_robot = PoseGaussian{};
    return;
  }
  const PoseGaussian& prior = *frame.previous_map_from_robot;
  // The odometry as read, and with its estimated systematic errors taken out (which is what the
  // prediction, the fusion and the later stages use).
  std::optional<Pose2> odometry_as_read;
  if (frame.odometry_increment) {
    odometry_as_read = frame.odometry_increment->mean;
    frame.odometry_increment->mean = calibration_.Correct(*odometry_as_read);
  }
  UpdateVelocityWindow(frame, prior.mean);
  const PoseGaussian prediction = Predict(frame);

  frame.increment = prediction;
  frame.motion_source = MotionSource::kPrediction;
  bool well_matched = false;  // with odometry, accepted and not degenerate: the calibration's span goes on
  if (frame.odometry_increment && !options_.match_with_odometry) {
    frame.motion_source = MotionSource::kOdometry;
  } else if (!submap_->empty()) {
    const IcpScanMatcher::Cloud::Ptr source = ToCloud(frame.points_robot);
    MatchResult result = MatchScan(frame, source, prior.mean, prediction);
    Summarize(result, &frame.match);
    if (result.accepted)
      well_matched = TakeMatch(frame, *source, prior.mean, prediction, odometry_as_read.has_value(), &result);
  }
  calibration_.FinishFrame(well_matched ? odometry_as_read : std::nullopt);
  frame.map_from_robot = Compose(prior, frame.increment);
}

void MotionEstimator::UpdateVelocityWindow(const Frame& frame, const Pose2& prior) {
  // A loop closure moved the previous pose after this estimator saw it: the velocity window moves
  // with it (else the correction is taken for motion), and the calibration's span ends.
  if (frame.previous_belief_moved) {
    for (auto& [time, pose] : recent_poses_) pose = *frame.previous_belief_moved * pose;
    calibration_.FinishFrame(std::nullopt);
  }
  calibration_.StartFrame(prior);
  // The motion across a gap is no velocity, so a gap restarts the window, and so does a
  // relocalization.
  if (frame.previous_belief_reset ||
      (!recent_poses_.empty() && frame.previous_time_seconds - recent_poses_.back().first > options_.gap_seconds))
    recent_poses_.clear();
  recent_poses_.emplace_back(frame.previous_time_seconds, prior);
  while (recent_poses_.size() > options_.velocity_window_frames + 1) recent_poses_.pop_front();
}

PoseGaussian MotionEstimator::Predict(const Frame& frame) const {
  if (frame.odometry_increment) return *frame.odometry_increment;
  // Constant velocity: the mean motion per frame over the window. Its uncertainty grows with
  // the time since the previous frame, but never below the window's mean interval (jittered
  // stamps). Some logs stamp a scan late; the file order stands and a negative interval counts
  // as none.
  const double interval = std::max(0.0, frame.time_seconds - frame.previous_time_seconds);
  PoseGaussian prediction;
  double mean_interval = 0.0;
  if (recent_poses_.size() >= 2) {
    const auto& [oldest_time, oldest] = recent_poses_.front();
    const auto& [newest_time, newest] = recent_poses_.back();
    const double frames = static_cast<double>(recent_poses_.size() - 1);
    prediction.mean = Pose2::FromVector(Between(oldest, newest).vector() / frames);
    mean_interval = std::max(0.0, newest_time - oldest_time) / frames;
  }
  const double dt = std::max({interval, mean_interval, 0.05});
  const double sigma_t = options_.prediction_translation_stddev_meters_per_second * dt;
  const double sigma_r = options_.prediction_rotation_stddev_radians_per_second * dt;
  prediction.covariance = Eigen::Vector3d(sigma_t * sigma_t, sigma_t * sigma_t, sigma_r * sigma_r).asDiagonal();
  return prediction;
}

MatchResult MotionEstimator::MatchScan(const Frame& frame, const IcpScanMatcher::Cloud::ConstPtr& source,
                                       const Pose2& prior, const PoseGaussian& prediction) {
  if (submap_->version() != matcher_target_version_) {
    matcher_.setInputTarget(submap_->cloud());
    matcher_target_version_ = submap_->version();
  }
  MatchResult result = matcher_.Match(source, prior * prediction.mean);
  const double interval = frame.time_seconds - frame.previous_time_seconds;
  if (!frame.odometry_increment && options_.gap_search_step_radians > 0.0 && interval > options_.gap_seconds)
    result = SearchHeadingsAfterGap(source, prior * prediction.mean, prediction, std::move(result));
  KeepNearThePrediction(frame, source, prior, prediction, &result);
  return result;
}

MatchResult MotionEstimator::SearchHeadingsAfterGap(const IcpScanMatcher::Cloud::ConstPtr& source,
                                                    const Pose2& predicted, const PoseGaussian& prediction,
                                                    MatchResult plain) {
  // Across a gap without odometry the heading may have changed by any amount: retry from
  // headings around the prediction. Of the accepted matches whose inlier fraction is within
  // gap_search_min_gain of the best, the one nearest the predicted heading wins (a symmetric
  // place, such as a round hall, fits a scan turned by π almost as well).
  MatchResult result = std::move(plain);
  const double reach = std::min(M_PI, 2.0 * std::sqrt(prediction.covariance(2, 2)));
  std::vector<MatchResult> accepted;
  if (result.accepted) accepted.push_back(result);
  for (double offset = options_.gap_search_step_radians; offset <= reach; offset += options_.gap_search_step_radians) {
    for (const double signed_offset : {offset, -offset}) {
      MatchResult candidate = matcher_.Match(source, predicted * Pose2(0.0, 0.0, signed_offset));
      if (candidate.accepted) accepted.push_back(std::move(candidate));
    }
  }
  double best_fraction = 0.0;
  for (const auto& candidate : accepted) best_fraction = std::max(best_fraction, candidate.inlier_fraction);
  double nearest = std::numeric_limits<double>::infinity();
  for (auto& candidate : accepted) {
    const double turn = std::abs(NormalizeAngle(candidate.target_from_source.theta() - predicted.theta()));
    if (candidate.inlier_fraction >= best_fraction - options_.gap_search_min_gain && turn < nearest) {
      nearest = turn;
      result = std::move(candidate);
    }
  }
  return result;
}

void MotionEstimator::KeepNearThePrediction(const Frame& frame, const IcpScanMatcher::Cloud::ConstPtr& source,
                                            const Pose2& prior, const PoseGaussian& prediction, MatchResult* match) {
  // Without odometry, an accepted match far outside the constant-velocity prediction (a jump no
  // robot makes in one frame) may be the coarse gate's doing: the scan carried onto a repeated
  // structure beside the true pose. Matched again from the prediction with the fine gate alone,
  // a match that agrees with the prediction wins. A window of one pose predicts nothing.
  if (frame.odometry_increment || !match->accepted || recent_poses_.size() < 2 ||
      options_.prediction_disagreement_chi2 <= 0.0)
    return;
  const auto disagreement = [&](const MatchResult& r) {
    return MahalanobisSquared(IncrementFrom(prior, r), prediction);
  };
  if (disagreement(*match) <= options_.prediction_disagreement_chi2) return;
  MatchResult near = matcher_.MatchNear(source, prior * prediction.mean);
  if (near.accepted && disagreement(near) <= options_.prediction_disagreement_chi2) *match = std::move(near);
}

bool MotionEstimator::TakeMatch(Frame& frame, const IcpScanMatcher::Cloud& source, const Pose2& prior,
                                const PoseGaussian& prediction, bool has_odometry_reading, MatchResult* result) {
  // The anisotropy test only with odometry: without it the weak match is the best there is,
  // unless the matcher kept the constant-velocity guess along a direction the scan does not
  // constrain (IcpOptions::weak_axis_keeps_guess_anisotropy).
  std::optional<Eigen::Vector2d> axis =
      DegenerateTranslationAxis(result->covariance, frame.odometry_increment ? options_.degenerate_anisotropy : 0.0,
                                options_.degenerate_stddev_meters);
  const bool velocity_along_axis =
      !frame.odometry_increment && !result->guess_kept_along.isZero() && recent_poses_.size() >= 2;
  if (velocity_along_axis) axis = result->guess_kept_along;
  frame.match.degenerate = axis.has_value();
  if (axis && (frame.odometry_increment || velocity_along_axis) && options_.hold_degenerate_axis) {
    frame.match.degenerate_direction_map = *axis;
    FreeTranslationAxis(*axis, options_.icp.covariance_scale, &result->covariance);
  }
  const PoseGaussian matched = IncrementFrom(prior, *result);
  if (const auto apart = MovesWithTheRobot(frame, source, result->target_from_source, matched, prior)) {
    frame.match.accepted = false;
    frame.match.failure = "follows something that moves with the robot";
    frame.match.moving_with_the_robot = true;
    frame.match.degenerate = false;
    // The map correction keeps the odometry's pose along the direction of the disagreement: the
    // grid sees the moving thing too.
    frame.match.degenerate_direction_map = options_.hold_degenerate_axis ? *apart : Eigen::Vector2d::Zero();
    frame.increment = *frame.odometry_increment;
    frame.motion_source = MotionSource::kOdometry;
    return false;
  }
  if (options_.fuse_odometry && frame.odometry_increment) {
    frame.increment = FuseIndependent(matched, *frame.odometry_increment);
    frame.motion_source = MotionSource::kScanMatchFused;
  } else if (options_.fuse_prediction && !frame.odometry_increment && recent_poses_.size() >= 2) {
    frame.increment = FuseIndependent(matched, prediction);
    frame.motion_source = MotionSource::kScanMatchFused;
  } else {
    frame.increment = matched;
    frame.motion_source = MotionSource::kScanMatch;
  }
  return has_odometry_reading && !frame.match.degenerate && !frame.previous_belief_reset;
}

std::optional<Eigen::Vector2d> MotionEstimator::MovesWithTheRobot(const Frame& frame,
                                                                  const IcpScanMatcher::Cloud& source,
                                                                  const Pose2& match_map_pose,
                                                                  const PoseGaussian& matched, const Pose2& prior) {
  // A match and an odometry increment that cannot both be right, where only a few points tell
  // them apart: something in view moved with the robot (a person walking ahead in a corridor
  // holds the match still). Where most of the scan tells them apart, the odometry is wrong (a
  // slip) and the fusion goes on.
  if (!options_.fuse_odometry || !options_.map_corrects_the_pose || !frame.odometry_increment ||
      options_.odometry_disagreement_chi2 <= 0.0)
    return std::nullopt;
  const PoseGaussian& odometry = *frame.odometry_increment;
  if (MahalanobisSquared(matched, odometry) <= options_.odometry_disagreement_chi2) return std::nullopt;
  const Eigen::Vector2d apart = matched.mean.translation() - odometry.mean.translation();
  const Discrimination discriminating = matcher_.Discriminate(
      source, match_map_pose, prior * odometry.mean, std::max(options_.disagreement_margin_meters, 0.5 * apart.norm()));
  if (discriminating.fraction >= options_.max_discriminating_fraction ||
      discriminating.extent_meters > options_.moving_object_max_extent_meters)
    return std::nullopt;
  // One such frame may be a correction the odometry missed (a door jamb seen again after a
  // slip); a second within moving_object_memory_seconds is something that moves.
  const bool suspected = frame.time_seconds - last_disagreement_seconds_ <= options_.moving_object_memory_seconds;
  last_disagreement_seconds_ = frame.time_seconds;
  if (!suspected) return std::nullopt;
  return apart.norm() > 0.0 ? Eigen::Vector2d(prior.rotation() * apart.normalized()) : Eigen::Vector2d::Zero();
}

}  // namespace raslam::registration
