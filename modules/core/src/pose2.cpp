#include "raslam/core/pose2.hpp"

#include <Eigen/Geometry>

namespace raslam {

double NormalizeAngle(double angle_radians) {
  if (angle_radians > -M_PI && angle_radians <= M_PI) return angle_radians;  // the common case
  double a = std::remainder(angle_radians, 2.0 * M_PI);                      // in [-pi, pi]
  if (a <= -M_PI) a += 2.0 * M_PI;
  return a;
}

Pose2 Pose2::FromMatrix(const Eigen::Matrix3d& m) { return {m(0, 2), m(1, 2), std::atan2(m(1, 0), m(0, 0))}; }

Eigen::Matrix2d Pose2::rotation() const { return Eigen::Rotation2Dd(theta_).toRotationMatrix(); }

Eigen::Matrix3d Pose2::matrix() const {
  Eigen::Matrix3d m = Eigen::Matrix3d::Identity();
  m.topLeftCorner<2, 2>() = rotation();
  m(0, 2) = x_;
  m(1, 2) = y_;
  return m;
}

Pose2 Pose2::operator*(const Pose2& other) const {
  const double c = std::cos(theta_), s = std::sin(theta_);
  return {x_ + c * other.x_ - s * other.y_, y_ + s * other.x_ + c * other.y_, theta_ + other.theta_};
}

Eigen::Vector2d Pose2::operator*(const Eigen::Vector2d& point) const {
  const double c = std::cos(theta_), s = std::sin(theta_);
  return {x_ + c * point.x() - s * point.y(), y_ + s * point.x() + c * point.y()};
}

Pose2 Pose2::inverse() const {
  const double c = std::cos(theta_), s = std::sin(theta_);
  return {-c * x_ - s * y_, s * x_ - c * y_, -theta_};
}

Eigen::Matrix3d Pose2::Adjoint() const {
  Eigen::Matrix3d adj = Eigen::Matrix3d::Identity();
  adj.topLeftCorner<2, 2>() = rotation();
  adj(0, 2) = y_;
  adj(1, 2) = -x_;
  return adj;
}

void ComposeJacobians(const Pose2& a, const Pose2& b, Eigen::Matrix3d* d_a, Eigen::Matrix3d* d_b) {
  const double c = std::cos(a.theta()), s = std::sin(a.theta());
  if (d_a != nullptr) {
    *d_a = Eigen::Matrix3d::Identity();
    (*d_a)(0, 2) = -s * b.x() - c * b.y();
    (*d_a)(1, 2) = c * b.x() - s * b.y();
  }
  if (d_b != nullptr) {
    *d_b = Eigen::Matrix3d::Identity();
    d_b->topLeftCorner<2, 2>() = a.rotation();
  }
}

PoseGaussian Compose(const PoseGaussian& a, const PoseGaussian& b) {
  Eigen::Matrix3d j_a, j_b;
  ComposeJacobians(a.mean, b.mean, &j_a, &j_b);
  PoseGaussian out;
  out.mean = a.mean * b.mean;
  out.covariance = j_a * a.covariance * j_a.transpose() + j_b * b.covariance * j_b.transpose();
  return out;
}

}  // namespace raslam
