#include "raslam/registration/odometry_calibration.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/LU>

#include "raslam/core/require.hpp"

namespace raslam::registration {
namespace {

constexpr const char* kOptions = "OdometryCalibrationOptions";

}  // namespace

void Validate(const OdometryCalibrationOptions& o) {
  RequireOption(kOptions, o.memory_meters > 0.0, "memory_meters", "> 0");
  RequireOption(kOptions, o.memory_radians > 0.0, "memory_radians", "> 0");
  RequireOption(kOptions, o.prior_meters > 0.0, "prior_meters", "> 0");
  RequireOption(kOptions, o.prior_radians > 0.0, "prior_radians", "> 0");
  RequireOption(kOptions, o.max_scale_error >= 0.0 && o.max_scale_error < 1.0, "max_scale_error", "in [0, 1)");
  RequireOption(kOptions, o.max_drift_radians_per_meter >= 0.0, "max_drift_radians_per_meter", ">= 0");
  RequireOption(kOptions, o.max_disagreement > 0.0, "max_disagreement", "> 0");
}

OdometryCalibration::OdometryCalibration(const OdometryCalibrationOptions& options) : options_(options) {
  Validate(options_);
  // The prior: prior_meters driven at scale 1; for the rotation, prior_radians turned at scale 1
  // and prior_meters driven straight without drift, each as one observation of that size.
  translation_weight_ = options_.prior_meters;
  translation_sum_ = options_.prior_meters;
  rotation_normal_ << options_.prior_radians, 0.0, 0.0, options_.prior_meters;
  rotation_rhs_ << options_.prior_radians, 0.0;
}

Pose2 OdometryCalibration::Correct(const Pose2& odometry) const {
  if (!options_.enabled) return odometry;
  const double distance = odometry.translation().norm();
  return Pose2(translation_scale_ * odometry.x(), translation_scale_ * odometry.y(),
               rotation_scale_ * odometry.theta() + drift_radians_per_meter_ * distance);
}

bool OdometryCalibration::Observe(const Pose2& odometry, const Pose2& matched) {
  if (!options_.enabled) return false;
  const Eigen::Vector2d o = odometry.translation(), m = matched.translation();
  const double distance = o.norm(), turn = std::abs(odometry.theta());
  if (distance < 1e-4 && turn < 1e-4) return false;  // standing still says nothing about a scale
  const Pose2 predicted = Correct(odometry);
  if ((m - predicted.translation()).norm() > 0.02 + options_.max_disagreement * distance ||
      std::abs(NormalizeAngle(matched.theta() - predicted.theta())) >
          0.02 + options_.max_disagreement * turn + 2.0 * options_.max_drift_radians_per_meter * distance)
    return false;
  const double forget = std::exp(-(distance / options_.memory_meters + turn / options_.memory_radians));
  if (distance >= 1e-4) {
    translation_weight_ = forget * translation_weight_ + distance;
    translation_sum_ = forget * translation_sum_ + m.dot(o) / distance;
  }
  // Each observation weighs by its size (a radian turned counts as a metre driven), as the prior
  // does: ten frames of 0.1 m weigh as one of 1 m.
  const Eigen::Vector2d regressors(odometry.theta(), distance);
  const double weight = 1.0 / (distance + turn);
  rotation_normal_ = forget * rotation_normal_ + weight * regressors * regressors.transpose();
  rotation_rhs_ = forget * rotation_rhs_ + weight * regressors * matched.theta();
  ++observations_;
  Solve();
  return true;
}

void OdometryCalibration::StartFrame(const Pose2& previous_final_pose) {
  if (!options_.enabled) return;
  if (span_ &&
      (span_->odometry.translation().norm() >= kSpanMeters || std::abs(span_->odometry.theta()) >= kSpanRadians)) {
    Observe(span_->odometry, Between(span_->start, previous_final_pose));
    span_.reset();
  }
  if (!span_) span_ = Span{previous_final_pose, Pose2()};
}

void OdometryCalibration::FinishFrame(const std::optional<Pose2>& well_matched_odometry) {
  if (!options_.enabled) return;
  if (well_matched_odometry && span_)
    span_->odometry = span_->odometry * *well_matched_odometry;
  else
    span_.reset();
}

void OdometryCalibration::Solve() {
  const double s = options_.max_scale_error, d = options_.max_drift_radians_per_meter;
  translation_scale_ = std::clamp(translation_sum_ / translation_weight_, 1.0 - s, 1.0 + s);
  const Eigen::Vector2d solution = rotation_normal_.fullPivLu().solve(rotation_rhs_);
  if (!solution.allFinite()) return;
  rotation_scale_ = std::clamp(solution(0), 1.0 - s, 1.0 + s);
  drift_radians_per_meter_ = std::clamp(solution(1), -d, d);
}

}  // namespace raslam::registration
