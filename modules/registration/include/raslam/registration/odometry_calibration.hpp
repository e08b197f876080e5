#pragma once

#include <cstddef>
#include <optional>

#include <Eigen/Core>

#include "raslam/core/pose2.hpp"

namespace raslam::registration {

/// The systematic errors of wheel odometry (Borenstein & Feng 1996): a translation scale (a
/// wheel radius off), a rotation scale (the wheel base off) and a heading drift per metre (the
/// two wheels' radii unequal). Estimated online from the increments where a scan match is well
/// constrained, so that where it is not (a bare corridor, where the odometry carries the
/// motion along the axis) the odometry's own bias is taken out.
struct OdometryCalibrationOptions {
  /// Off by default: it recovers a simulated robot's scale and heading drift, but the errors
  /// that remain on the simulated family are the loop closure's and the walkers', not the
  /// odometry's bias, and it made them larger (BENCHMARKS.md, issue 15 notes).
  bool enabled = false;
  /// An observation made this many metres driven (or radians turned) ago weighs e⁻¹ of a new
  /// one: a bias that changes (a load, a tyre) is followed within about this distance.
  double memory_meters = 30.0;
  double memory_radians = 30.0;
  /// Until the robot has driven about this far (turned about this much) the estimate stays near
  /// no error: a prior worth this many metres (radians) of observations, forgotten like them.
  double prior_meters = 5.0;
  double prior_radians = 3.0;
  /// Estimates are clamped to 1 ± max_scale_error and ± max_drift_radians_per_meter.
  double max_scale_error = 0.05;
  double max_drift_radians_per_meter = 0.035;  ///< 2°/m
  /// An increment whose match and corrected odometry differ by more than this part of the
  /// motion (plus 0.02 m; in heading plus 0.02 rad and twice max_drift_radians_per_meter per
  /// metre, so that a drift that changes sign is still followed) is a slip or a bad match and
  /// is not used (a fraction).
  double max_disagreement = 0.2;
};

/// Throws std::invalid_argument naming the offending field.
void Validate(const OdometryCalibrationOptions& options);

class OdometryCalibration {
 public:
  explicit OdometryCalibration(const OdometryCalibrationOptions& options = {});

  /// One increment seen by both the odometry (as read, uncorrected) and a well-constrained scan
  /// match, both in the previous robot frame. Returns false when it was not used (disabled, a
  /// slip, or no motion).
  bool Observe(const Pose2& odometry, const Pose2& matched);

  /// `odometry` (an increment as read) with the estimated errors taken out.
  Pose2 Correct(const Pose2& odometry) const;

  /// Frame by frame, the way MotionEstimator feeds it: a span of frames well matched in a row,
  /// 2 m driven or 0.5 rad turned, is one Observe() of the odometry over it against the final
  /// poses at its ends (a single frame's match is biased by a percent or more). StartFrame
  /// takes the final pose of the frame before (it ends a span that is long enough and starts
  /// one); FinishFrame the frame's increment as read when it was well matched (the span goes
  /// on), else nullopt (the next frame starts a new span). Nothing when disabled.
  void StartFrame(const Pose2& previous_final_pose);
  void FinishFrame(const std::optional<Pose2>& well_matched_odometry);

  double translation_scale() const { return translation_scale_; }
  double rotation_scale() const { return rotation_scale_; }
  double drift_radians_per_meter() const { return drift_radians_per_meter_; }
  std::size_t observations() const { return observations_; }

 private:
  void Solve();

  OdometryCalibrationOptions options_;
  // Translation: Σ w·(m·o)/|o| over Σ w·|o| (each metre driven one vote), with forgetting.
  double translation_weight_, translation_sum_;
  // Rotation: least squares of m_θ = s_r·o_θ + d·|o| (normal equations), with forgetting.
  Eigen::Matrix2d rotation_normal_;
  Eigen::Vector2d rotation_rhs_;
  double translation_scale_ = 1.0, rotation_scale_ = 1.0, drift_radians_per_meter_ = 0.0;
  std::size_t observations_ = 0;
  /// The frames well matched in a row: the final pose before the first, and the odometry since.
  struct Span {
    Pose2 start;
    Pose2 odometry;
  };
  std::optional<Span> span_;
  static constexpr double kSpanMeters = 2.0;
  static constexpr double kSpanRadians = 0.5;
};

}  // namespace raslam::registration
