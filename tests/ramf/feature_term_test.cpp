#include <gtest/gtest.h>

#include <cmath>

#include "raslam/gpf/feature_likelihood_term.hpp"
#include "raslam/gpf/gaussian_particle_filter.hpp"

namespace raslam::gpf {
namespace {

// Landmarks at known places, observed from the true pose; the mode of prior × term lands on the
// truth from a prior that is off, and the filter with that proposal agrees.
TEST(FeatureLikelihoodTerm, ModeAndFilterRecoverThePose) {
  const Pose2 truth(2.0, 1.0, 0.3);
  FeatureLikelihoodTerm::Matches matches;
  for (const Eigen::Vector2d& landmark :
       {Eigen::Vector2d(8.0, 1.0), Eigen::Vector2d(4.0, 7.0), Eigen::Vector2d(-3.0, 4.0)}) {
    FeatureMatch m;
    m.landmark_map = landmark;
    m.landmark_covariance = Eigen::Matrix2d::Identity() * 1e-4;
    m.observed_robot = truth.inverse() * landmark;
    m.observation_covariance = Eigen::Matrix2d::Identity() * 1e-4;
    matches.push_back(m);
  }
  FeatureLikelihoodTerm term;
  term.SetMatches(matches);
  PoseGaussian prior;
  prior.mean = Pose2(2.3, 0.8, 0.25);
  prior.covariance = Eigen::Vector3d(0.25, 0.25, 0.04).asDiagonal();
  const PoseGaussian mode = term.Mode(prior);
  EXPECT_NEAR(mode.mean.x(), truth.x(), 0.005);
  EXPECT_NEAR(mode.mean.y(), truth.y(), 0.005);
  EXPECT_NEAR(mode.mean.theta(), truth.theta(), 0.001);
  EXPECT_LT(mode.covariance(0, 0), 1e-3);
  EXPECT_GT(term.LogLikelihood(truth), term.LogLikelihood(prior.mean));
  EXPECT_NEAR(term.LogLikelihood(truth), 0.0, 1e-12);

  GaussianParticleFilter filter;
  const UpdateResult update = filter.Update(prior, mode, {&term});
  EXPECT_NEAR(update.posterior.mean.x(), truth.x(), 0.005);
  EXPECT_NEAR(update.posterior.mean.theta(), truth.theta(), 0.002);
  EXPECT_GT(update.effective_sample_size, 50.0);
}

TEST(FeatureLikelihoodTerm, WithoutMatchesTheModeIsThePrior) {
  FeatureLikelihoodTerm term;
  PoseGaussian prior;
  prior.mean = Pose2(1.0, 2.0, 0.5);
  prior.covariance = Eigen::Matrix3d::Identity();
  EXPECT_EQ(term.Mode(prior).mean.x(), 1.0);
  EXPECT_EQ(term.LogLikelihood(Pose2()), 0.0);
}

}  // namespace
}  // namespace raslam::gpf
