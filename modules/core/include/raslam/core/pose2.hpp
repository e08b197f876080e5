#pragma once

#include <cmath>

#include <Eigen/Core>

namespace raslam {

/// Wraps an angle to (-pi, pi].
double NormalizeAngle(double angle_radians);

/// A rigid motion of the plane, SE(2): rotation by `theta` (radians) then translation (x, y) in
/// metres. Named by frames at use: `map_from_robot` maps robot-frame points into the map frame,
/// and `map_from_robot * robot_from_laser` is `map_from_laser`.
class Pose2 {
 public:
  Pose2() = default;
  Pose2(double x, double y, double theta) : x_(x), y_(y), theta_(NormalizeAngle(theta)) {}
  static Pose2 FromVector(const Eigen::Vector3d& xytheta) { return {xytheta.x(), xytheta.y(), xytheta.z()}; }
  /// Pose of a homogeneous 3x3 matrix; the rotation part must be orthonormal.
  static Pose2 FromMatrix(const Eigen::Matrix3d& m);

  double x() const { return x_; }
  double y() const { return y_; }
  double theta() const { return theta_; }
  Eigen::Vector2d translation() const { return {x_, y_}; }
  Eigen::Matrix2d rotation() const;
  Eigen::Vector3d vector() const { return {x_, y_, theta_}; }
  Eigen::Matrix3d matrix() const;

  Pose2 operator*(const Pose2& other) const;
  Eigen::Vector2d operator*(const Eigen::Vector2d& point) const;
  Pose2 inverse() const;

  /// Adjoint: maps a tangent-space perturbation on the right of this pose to one on the left,
  /// in (x, y, theta) order. Used to carry covariances between frames.
  Eigen::Matrix3d Adjoint() const;

 private:
  double x_ = 0.0;
  double y_ = 0.0;
  double theta_ = 0.0;
};

/// `a.inverse() * b`: the motion from a to b expressed in a's frame.
inline Pose2 Between(const Pose2& a, const Pose2& b) { return a.inverse() * b; }

/// x, y and theta are all finite.
inline bool IsFinite(const Pose2& pose) {
  return std::isfinite(pose.x()) && std::isfinite(pose.y()) && std::isfinite(pose.theta());
}

/// Jacobians of `c = a * b` with respect to (x, y, theta) of a and of b, where the parameters are
/// the plain coordinates (not a tangent space). Used for first-order covariance propagation.
void ComposeJacobians(const Pose2& a, const Pose2& b, Eigen::Matrix3d* d_a, Eigen::Matrix3d* d_b);

/// A Gaussian over SE(2) coordinates (x, y, theta): mean and 3x3 covariance in m², m·rad, rad².
struct PoseGaussian {
  Pose2 mean;
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
};

/// First-order composition of independent Gaussians: mean a*b, covariance J_a Σ_a J_aᵀ + J_b Σ_b J_bᵀ.
PoseGaussian Compose(const PoseGaussian& a, const PoseGaussian& b);

}  // namespace raslam
