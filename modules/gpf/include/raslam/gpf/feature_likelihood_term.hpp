#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/StdVector>

#include "raslam/core/pose2.hpp"
#include "raslam/gpf/likelihood_term.hpp"

namespace raslam::gpf {

/// One observed point feature paired with the map landmark it was associated with.
struct FeatureMatch {
  Eigen::Vector2d observed_robot;                                        ///< centre, robot frame (m)
  Eigen::Matrix2d observation_covariance = Eigen::Matrix2d::Identity();  ///< of observed_robot (m²)
  Eigen::Vector2d landmark_map;                                          ///< landmark mean, map frame
  Eigen::Matrix2d landmark_covariance = Eigen::Matrix2d::Zero();         ///< (m²)
  EIGEN_MAKE_ALIGNED_OPERATOR_NEW
};

/// The feature term of DESIGN step 3: the Gaussian innovation of each associated landmark,
/// log p(z | x) = Σ −½ νᵢᵀ Sᵢ⁻¹ νᵢ with νᵢ = x ⊕ oᵢ − lᵢ and Sᵢ = Σ_lᵢ + R(θ) R_oᵢ R(θ)ᵀ
/// (landmarks independent given the path, as in the absolute map filter). SetMatches before each
/// update.
class FeatureLikelihoodTerm : public LikelihoodTerm {
 public:
  using Matches = std::vector<FeatureMatch, Eigen::aligned_allocator<FeatureMatch>>;

  void SetMatches(Matches matches) { matches_ = std::move(matches); }
  const Matches& matches() const { return matches_; }

  /// The maximum of prior × this term by Gauss-Newton from the prior mean (an iterated EKF
  /// update), with the inverse Hessian as covariance: the proposal the filter samples from.
  /// Returns the prior when there is no match. Throws std::invalid_argument unless the prior
  /// covariance is positive definite.
  PoseGaussian Mode(const PoseGaussian& prior, int iterations = 5) const;

  std::string name() const override { return "features"; }

 protected:
  double ComputeLogLikelihood(const Pose2& map_from_robot) const override;

 private:
  Matches matches_;
};

}  // namespace raslam::gpf
