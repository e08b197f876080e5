#include "gaussian_density.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

namespace raslam::gpf::internal {

CovarianceFactor FactorCovariance(const Eigen::Matrix3d& covariance, const char* what) {
  if (!covariance.allFinite()) throw std::invalid_argument(std::string(what) + ": covariance is not finite");
  const Eigen::Matrix3d symmetric = 0.5 * (covariance + covariance.transpose());
  CovarianceFactor factor;
  const Eigen::LLT<Eigen::Matrix3d> llt(symmetric);
  if (llt.info() == Eigen::Success) {
    factor.sqrt_covariance = llt.matrixL();
    factor.information = llt.solve(Eigen::Matrix3d::Identity());
    factor.log_determinant = 2.0 * factor.sqrt_covariance.diagonal().array().log().sum();
    return factor;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(symmetric);
  const Eigen::Vector3d values = eigen.eigenvalues();  // ascending
  if (values(0) < -1e-9 * std::max(values(2), 0.0))
    throw std::invalid_argument(std::string(what) + ": covariance is not positive semi-definite");
  const Eigen::Matrix3d& vectors = eigen.eigenvectors();
  const Eigen::Vector3d floored = values.cwiseMax(kCovarianceFloor);
  factor.sqrt_covariance = vectors * values.cwiseMax(0.0).cwiseSqrt().asDiagonal();
  factor.information = vectors * floored.cwiseInverse().asDiagonal() * vectors.transpose();
  factor.log_determinant = floored.array().log().sum();
  return factor;
}

}  // namespace raslam::gpf::internal
