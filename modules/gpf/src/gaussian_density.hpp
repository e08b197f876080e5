#pragma once

// Private helpers shared by the filter and the Gaussian term: factorising a 3x3 pose covariance
// once per call, and pose differences with the heading wrapped.

#include <cmath>

#include <Eigen/Core>

#include "raslam/core/pose2.hpp"

namespace raslam::gpf::internal {

/// Floor (m², rad²) below which a variance counts as zero: added to the diagonal of every fitted
/// covariance, and the smallest eigenvalue used to evaluate the density of a singular one.
constexpr double kCovarianceFloor = 1e-12;

/// What sampling from and evaluating N(μ, Σ) needs.
struct CovarianceFactor {
  Eigen::Matrix3d sqrt_covariance;  ///< S with S Sᵀ = Σ: x = μ + S z, z ~ N(0, I)
  Eigen::Matrix3d information;      ///< Σ⁻¹; eigenvalues floored at kCovarianceFloor if singular
  double log_determinant = 0.0;     ///< log det Σ, with the same floor
};

/// Cholesky (LLT) of the symmetrised Σ; when that fails (semi-definite, or indefinite by
/// round-off), an eigendecomposition with negative eigenvalues clamped to 0 for S. Throws
/// std::invalid_argument, message prefixed by `what`, when Σ is not finite or has an eigenvalue
/// below −1e-9 times its largest.
CovarianceFactor FactorCovariance(const Eigen::Matrix3d& covariance, const char* what);

/// `difference` wrapped to (−π, π], fast when it already is.
inline double WrapAngle(double difference_radians) {
  return (difference_radians > -M_PI && difference_radians <= M_PI) ? difference_radians
                                                                    : NormalizeAngle(difference_radians);
}

/// a − b in (x, y, θ) with the heading difference wrapped.
inline Eigen::Vector3d Difference(const Pose2& a, const Pose2& b) {
  return {a.x() - b.x(), a.y() - b.y(), WrapAngle(a.theta() - b.theta())};
}

}  // namespace raslam::gpf::internal
