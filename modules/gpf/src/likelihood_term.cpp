#include "raslam/gpf/likelihood_term.hpp"

#include <cmath>
#include <stdexcept>
#include <utility>

#include <Eigen/Cholesky>

#include "gaussian_density.hpp"

namespace raslam::gpf {

GaussianLikelihoodTerm::GaussianLikelihoodTerm(const PoseGaussian& measurement, std::string name)
    : measurement_(measurement), name_(std::move(name)) {
  const Eigen::Matrix3d& r = measurement_.covariance;
  const Eigen::LLT<Eigen::Matrix3d> llt(0.5 * (r + r.transpose()));
  if (!r.allFinite() || !measurement_.mean.vector().allFinite() || llt.info() != Eigen::Success)
    throw std::invalid_argument(
        "GaussianLikelihoodTerm: measurement must be finite with a symmetric positive definite "
        "covariance");
  information_ = llt.solve(Eigen::Matrix3d::Identity());
  const double log_determinant = 2.0 * llt.matrixLLT().diagonal().array().log().sum();
  log_normalizer_ = -0.5 * (3.0 * std::log(2.0 * M_PI) + log_determinant);
}

double GaussianLikelihoodTerm::ComputeLogLikelihood(const Pose2& map_from_robot) const {
  const Eigen::Vector3d innovation = internal::Difference(measurement_.mean, map_from_robot);
  return log_normalizer_ - 0.5 * innovation.dot(information_ * innovation);
}

}  // namespace raslam::gpf
