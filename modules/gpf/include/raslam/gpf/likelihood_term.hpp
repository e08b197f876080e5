#pragma once

#include <string>

#include <Eigen/Core>

#include "raslam/core/pose2.hpp"

namespace raslam::gpf {

/// One measurement model p(z | x) of the filter's update. The owner prepares a term for the
/// current frame (e.g. hands the grid term the frame's points) before the filter runs, so the
/// filter asks only for the pose. Terms are evaluated once per sample and must not change state
/// that affects later evaluations.
class LikelihoodTerm {
 public:
  virtual ~LikelihoodTerm() = default;

  /// log p(z | map_from_robot) up to a constant offset that is the same for every pose (the
  /// filter normalises the weights). Returns a finite value, or −inf for an impossible pose; the
  /// filter drops a sample whose weight is NaN or +inf as if it were −inf.
  double LogLikelihood(const Pose2& map_from_robot) const { return ComputeLogLikelihood(map_from_robot); }

  /// A short name for reports ("grid", "features").
  virtual std::string name() const = 0;

 protected:
  virtual double ComputeLogLikelihood(const Pose2& map_from_robot) const = 0;
};

/// A direct measurement z of the pose with covariance R: log N(z; x, R), the heading difference
/// wrapped to (−π, π]. Includes the normalising constant, so it is the exact log density.
class GaussianLikelihoodTerm : public LikelihoodTerm {
 public:
  /// Throws std::invalid_argument unless the covariance is finite and symmetric positive
  /// definite.
  explicit GaussianLikelihoodTerm(const PoseGaussian& measurement, std::string name = "gaussian_pose");

  std::string name() const override { return name_; }
  const PoseGaussian& measurement() const { return measurement_; }

 protected:
  double ComputeLogLikelihood(const Pose2& map_from_robot) const override;

 private:
  PoseGaussian measurement_;
  std::string name_;
  Eigen::Matrix3d information_;  ///< R⁻¹
  double log_normalizer_;        ///< −½ log det(2πR)
};

}  // namespace raslam::gpf
