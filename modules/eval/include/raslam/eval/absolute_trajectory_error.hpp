#pragma once

#include <cstddef>
#include <vector>

#include <Eigen/Core>

#include "raslam/core/pose2.hpp"
#include "raslam/core/trajectory.hpp"

namespace raslam::eval {

/// A measured position at a time (a GPS fix), in the reference frame's metres.
struct PositionFix {
  double time_seconds = 0.0;
  Eigen::Vector2d position_meters = Eigen::Vector2d::Zero();
};

struct AbsoluteTrajectoryOptions {
  /// Speed gate: a fix is a fault when reaching it from the last fix kept by this gate needs
  /// more than this speed (after the allowance below). The Victoria Park car stays under 6.7 m/s.
  double max_speed_meters_per_second = 10.0;
  /// Distance forgiven to the speed gate for the fixes' own noise (metre-level GPS, 0.2 s apart).
  double speed_gate_allowance_meters = 1.0;
  /// Residual gate: after an alignment, fixes whose residual exceeds
  /// max(residual_gate_factor × median residual of the fixes in use, min_residual_gate_meters)
  /// are faults; realign on the rest and repeat, at most residual_gate_rounds times.
  double residual_gate_factor = 3.0;
  double min_residual_gate_meters = 0.1;
  int residual_gate_rounds = 5;
  /// A fix between two trajectory poses further apart in time than this is not compared (no
  /// interpolation across a gap in the trajectory).
  double max_interpolation_gap_seconds = 1.0;
};

/// Absolute trajectory error against positions (Sturm et al. 2012's ATE, on SE(2), no scale).
struct AbsoluteTrajectoryErrors {
  std::size_t fixes = 0;               ///< fixes given
  std::size_t outside_trajectory = 0;  ///< before, after, or in a gap of the trajectory
  std::size_t gated_by_speed = 0;      ///< of the fixes inside the trajectory
  std::size_t gated_by_residual = 0;
  std::size_t used = 0;  ///< fixes the statistics are over
  std::size_t gated() const { return gated_by_speed + gated_by_residual; }
  /// False when fewer than two fixes were left to align; then the statistics are 0 and the
  /// transform the identity.
  bool aligned = false;
  int residual_rounds = 0;  ///< alignments after the first one
  /// Maps the trajectory's frame onto the fixes' frame: fix ≈ reference_from_trajectory · position.
  Pose2 reference_from_trajectory;
  double rmse_meters = 0.0;  ///< of the residuals |fix − reference_from_trajectory · p|
  double mean_meters = 0.0;
  double median_meters = 0.0;
  double max_meters = 0.0;
};

/// Compares the positions of `trajectory` (the translation of each pose: for a laser trajectory,
/// the laser's position) with `fixes`:
/// 1. Interpolation: at each fix time inside the trajectory's span, the position is interpolated
///    linearly between the two poses around it (an exact time match takes that pose). Fixes
///    outside the span, or between poses more than max_interpolation_gap_seconds apart, are
///    counted in outside_trajectory and dropped. The trajectory is ordered by time_seconds first
///    (stable); poses need not be sorted.
/// 2. Speed gate, over the remaining fixes in time order: the first fix is kept; each later fix
///    is kept when max(0, |p − q| − speed_gate_allowance_meters) / (t − t_q) <=
///    max_speed_meters_per_second, where (t_q, q) is the last fix kept so far; otherwise it is
///    gated. Comparing with the last kept fix (not the previous one) catches a jump and the
///    return from it; after a lasting jump, fixes are kept again once the distance can have been
///    driven.
/// 3. Alignment: the rigid motion (rotation and translation, no scale) minimizing the sum of
///    squared residuals over the kept fixes, in closed form (Umeyama 1991, 2D: rotation from
///    the centred cross-covariance, θ = atan2(Σ p × q, Σ p · q)).
/// 4. Residual gate, up to residual_gate_rounds times: with the current alignment, every fix
///    that passed the speed gate whose residual is <= max(residual_gate_factor × median of the
///    residuals of the fixes in use, min_residual_gate_meters) is in use, the others are gated
///    (a fix gated in one round can come back in a later one); realign on the fixes in use. Stops
///    early when the set does not change, or when fewer than two fixes would remain.
/// The statistics are of the residuals of the fixes in use under the final alignment.
/// Throws std::invalid_argument naming the field on invalid options. Note that the residual
/// gate also trims the real error's tail: on a drifting trajectory, ATE reads lower than it is.
AbsoluteTrajectoryErrors EvaluateAbsoluteTrajectory(const Trajectory& trajectory, const std::vector<PositionFix>& fixes,
                                                    const AbsoluteTrajectoryOptions& options = {});

/// The rigid motion T minimizing Σ |T · from_i − to_i|² (Umeyama 1991, 2D, no scale). With one
/// pair, or when all `from` points coincide, the rotation is undetermined and taken as 0 (T
/// translates centroid onto centroid); with none, T is the identity. Throws
/// std::invalid_argument when the sizes differ.
Pose2 AlignRigid2D(const std::vector<Eigen::Vector2d>& from, const std::vector<Eigen::Vector2d>& to);

}  // namespace raslam::eval
