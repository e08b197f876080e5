#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include "raslam/core/pose2.hpp"
#include "raslam/gpf/gaussian_particle_filter.hpp"
#include "raslam/gpf/likelihood_term.hpp"
#include "test_support.hpp"

namespace raslam::gpf {
namespace {

using testing::PosesNear;

constexpr double kInf = std::numeric_limits<double>::infinity();

// Monte-Carlo tolerances. A self-normalised importance-sampling estimate from weights with
// effective sample size ESS has, to first order (Kong 1992), the error of ESS independent draws
// from the posterior N(x̂, P): the mean has standard error sqrt(P_ii / ESS), a covariance entry
// sqrt((P_ii P_jj + P_ij²) / ESS) (Wishart). Tolerances are kSigmas of those; the tests also
// require ESS >= kMinEssFraction · N, so a tolerance can never exceed kSigmas standard errors of
// kMinEssFraction · N draws (with N = 20000: 5 standard errors of 4000 draws).
constexpr double kSigmas = 5.0;
constexpr double kMinEssFraction = 0.2;
constexpr int kMonteCarloSamples = 20000;

Eigen::Matrix3d Covariance(const Eigen::Vector3d& stddev, double rho_xy, double rho_xt, double rho_yt) {
  Eigen::Matrix3d correlation;
  correlation << 1.0, rho_xy, rho_xt, rho_xy, 1.0, rho_yt, rho_xt, rho_yt, 1.0;
  return stddev.asDiagonal() * correlation * stddev.asDiagonal();
}

PoseGaussian Gaussian(const Pose2& mean, const Eigen::Matrix3d& covariance) {
  PoseGaussian g;
  g.mean = mean;
  g.covariance = covariance;
  return g;
}

// The Kalman update for a direct measurement of the whole state (H = I), headings small enough
// that (x, y, θ) is a linear space: P⁺ = (P⁻¹ + R⁻¹)⁻¹, x⁺ = P⁺ (P⁻¹ x̂ + R⁻¹ z).
PoseGaussian KalmanUpdate(const PoseGaussian& prior, const PoseGaussian& measurement) {
  const Eigen::Matrix3d p_inv = prior.covariance.inverse();
  const Eigen::Matrix3d r_inv = measurement.covariance.inverse();
  const Eigen::Matrix3d posterior = (p_inv + r_inv).inverse();
  return Gaussian(Pose2::FromVector(posterior * (p_inv * prior.mean.vector() + r_inv * measurement.mean.vector())),
                  posterior);
}

std::string Describe(const PoseGaussian& g) {
  std::ostringstream text;
  text << "mean (" << g.mean.x() << ", " << g.mean.y() << ", " << g.mean.theta() << ") covariance ["
       << g.covariance.format(Eigen::IOFormat(4, 0, ", ", "; ")) << "]";
  return text.str();
}

// Mean and covariance of `actual` within kSigmas Monte-Carlo standard errors of `expected`,
// computed for `effective_samples` draws (see the tolerances above). Heading differences wrapped.
::testing::AssertionResult MatchesWithinMonteCarloError(const PoseGaussian& expected, const PoseGaussian& actual,
                                                        double effective_samples) {
  const Eigen::Matrix3d& p = expected.covariance;
  const Eigen::Vector3d d_mean(actual.mean.x() - expected.mean.x(), actual.mean.y() - expected.mean.y(),
                               NormalizeAngle(actual.mean.theta() - expected.mean.theta()));
  std::ostringstream failures;
  for (int i = 0; i < 3; ++i) {
    const double tolerance = kSigmas * std::sqrt(p(i, i) / effective_samples);
    if (!(std::abs(d_mean(i)) <= tolerance))
      failures << " mean[" << i << "] off by " << d_mean(i) << " > " << tolerance << ";";
    for (int j = i; j < 3; ++j) {
      const double cov_tolerance = kSigmas * std::sqrt((p(i, i) * p(j, j) + p(i, j) * p(i, j)) / effective_samples);
      const double d = actual.covariance(i, j) - p(i, j);
      if (!(std::abs(d) <= cov_tolerance))
        failures << " cov(" << i << "," << j << ") off by " << d << " > " << cov_tolerance << ";";
    }
  }
  const std::string text = "expected " + Describe(expected) + "\n  actual " + Describe(actual);
  if (failures.str().empty()) return ::testing::AssertionSuccess() << text;
  return ::testing::AssertionFailure() << text << "\n " << failures.str() << " (ESS " << effective_samples << ")";
}

GaussianParticleFilterOptions MonteCarloOptions(std::uint64_t seed = 1) {
  GaussianParticleFilterOptions options;
  options.sample_count = kMonteCarloSamples;
  options.seed = seed;
  return options;
}

// A term given by a function, for the cases the Gaussian term cannot express.
template <typename F>
class FunctionTerm : public LikelihoodTerm {
 public:
  explicit FunctionTerm(F f) : f_(f) {}
  std::string name() const override { return "function"; }

 protected:
  double ComputeLogLikelihood(const Pose2& map_from_robot) const override { return f_(map_from_robot); }

 private:
  F f_;
};
template <typename F>
FunctionTerm<F> MakeTerm(F f) {
  return FunctionTerm<F>(f);
}

// A small, fully known linear-Gaussian problem: a correlated prior and a correlated full-pose
// measurement about one standard deviation away, headings near 0.1 rad.
class LinearGaussianUpdate : public ::testing::Test {
 protected:
  const PoseGaussian prior_ = Gaussian(Pose2(1.0, 2.0, 0.10), Covariance({0.20, 0.15, 0.05}, 0.3, 0.1, -0.2));
  const PoseGaussian measurement_ = Gaussian(Pose2(1.25, 1.85, 0.16), Covariance({0.15, 0.20, 0.04}, -0.25, 0.0, 0.15));
  const GaussianLikelihoodTerm term_{measurement_};
  const PoseGaussian expected_ = KalmanUpdate(prior_, measurement_);
};

TEST_F(LinearGaussianUpdate, ProposalEqualToPriorGivesTheKalmanPosterior) {
  GaussianParticleFilter filter(MonteCarloOptions());
  const UpdateResult result = filter.Update(prior_, prior_, {&term_});
  ASSERT_FALSE(result.degenerate);
  ASSERT_GE(result.effective_sample_size, kMinEssFraction * kMonteCarloSamples);
  EXPECT_TRUE(MatchesWithinMonteCarloError(expected_, result.posterior, result.effective_sample_size));
}

TEST_F(LinearGaussianUpdate, ProposalAtTheMeasurementGivesTheSamePosterior) {
  // Sampling from N(z, R) rather than the prior: only the importance correction
  // N(x; prior) / N(x; proposal) keeps the answer. Without it the estimate would be
  // N(z, R/2); the check below makes sure the tolerances are tight enough to tell.
  GaussianParticleFilter filter(MonteCarloOptions());
  const UpdateResult result = filter.Update(prior_, measurement_, {&term_});
  ASSERT_FALSE(result.degenerate);
  ASSERT_GE(result.effective_sample_size, kMinEssFraction * kMonteCarloSamples);
  EXPECT_TRUE(MatchesWithinMonteCarloError(expected_, result.posterior, result.effective_sample_size));

  const PoseGaussian uncorrected = Gaussian(measurement_.mean, 0.5 * measurement_.covariance);
  EXPECT_FALSE(MatchesWithinMonteCarloError(expected_, uncorrected, kMinEssFraction * kMonteCarloSamples));
}

TEST_F(LinearGaussianUpdate, ScaledProposalGivesTheSamePosterior) {
  GaussianParticleFilterOptions options = MonteCarloOptions();
  options.proposal_scale = 2.0;
  GaussianParticleFilter filter(options);
  const UpdateResult result = filter.Update(prior_, measurement_, {&term_});
  ASSERT_FALSE(result.degenerate);
  ASSERT_GE(result.effective_sample_size, kMinEssFraction * kMonteCarloSamples);
  EXPECT_TRUE(MatchesWithinMonteCarloError(expected_, result.posterior, result.effective_sample_size));
}

TEST_F(LinearGaussianUpdate, TwoTermsAddInTheLogDomain) {
  // Two independent measurements z with 2R each carry the information of one with R.
  const GaussianLikelihoodTerm half_a(Gaussian(measurement_.mean, 2.0 * measurement_.covariance));
  const GaussianLikelihoodTerm half_b(Gaussian(measurement_.mean, 2.0 * measurement_.covariance));
  GaussianParticleFilter filter(MonteCarloOptions());
  const UpdateResult result = filter.Update(prior_, prior_, {&half_a, &half_b});
  ASSERT_GE(result.effective_sample_size, kMinEssFraction * kMonteCarloSamples);
  EXPECT_TRUE(MatchesWithinMonteCarloError(expected_, result.posterior, result.effective_sample_size));
}

TEST(GaussianParticleFilterPredict, MatchesFirstOrderComposeForSmallUncertainty) {
  // A 2 m step with a 0.3 rad turn, so the previous heading's uncertainty swings the new
  // position (what Compose's Jacobians capture and addition would not). Second-order effects
  // are ~ |u| σθ² / 2 = 1e-4 m in the mean, well under the Monte-Carlo tolerance (~1.3e-3 m).
  const PoseGaussian previous = Gaussian(Pose2(1.0, 2.0, 0.5), Covariance({0.03, 0.02, 0.01}, 0.2, 0.1, -0.1));
  const PoseGaussian increment = Gaussian(Pose2(2.0, 0.5, 0.3), Covariance({0.02, 0.01, 0.005}, 0.0, 0.0, 0.3));
  const PoseGaussian expected = Compose(previous, increment);
  GaussianParticleFilter filter(MonteCarloOptions());
  const PoseGaussian predicted = filter.Predict(previous, increment);
  EXPECT_TRUE(MatchesWithinMonteCarloError(expected, predicted, kMonteCarloSamples));

  const PoseGaussian added = Gaussian(Pose2::FromVector(previous.mean.vector() + increment.mean.vector()),
                                      previous.covariance + increment.covariance);
  EXPECT_FALSE(MatchesWithinMonteCarloError(expected, added, kMonteCarloSamples));
}

TEST(GaussianParticleFilterPredict, SemiDefiniteCovarianceIsSampledInItsSubspace) {
  // A heading known exactly and an exact increment: every sample has the same heading.
  const PoseGaussian previous = Gaussian(Pose2(0.0, 0.0, 0.4), Eigen::Vector3d(0.01, 0.01, 0.0).asDiagonal());
  const PoseGaussian increment = Gaussian(Pose2(0.0, 0.0, 0.2), Eigen::Matrix3d::Zero());
  GaussianParticleFilter filter(MonteCarloOptions());
  const PoseGaussian predicted = filter.Predict(previous, increment);
  EXPECT_NEAR(predicted.mean.theta(), 0.6, 1e-12);
  EXPECT_LE(predicted.covariance(2, 2), 1e-11);
  EXPECT_NEAR(predicted.covariance(0, 0), 0.01, kSigmas * 0.01 * std::sqrt(2.0 / kMonteCarloSamples));
  EXPECT_GT(predicted.covariance.determinant(), 0.0);  // the floor keeps it definite
}

class HeadingNearPi : public ::testing::Test {
 protected:
  // Prior at π − 0.01 and measurement at −π + 0.01 with equal uncertainty: the posterior heading
  // is π, with half the variance. An unwrapped mean would land near 0.
  const Eigen::Matrix3d covariance_ = Eigen::Vector3d(0.01, 0.01, 0.02 * 0.02).asDiagonal();
  const PoseGaussian prior_ = Gaussian(Pose2(0.5, -0.5, M_PI - 0.01), covariance_);
  const PoseGaussian measurement_ = Gaussian(Pose2(0.5, -0.5, -M_PI + 0.01), covariance_);
  const GaussianLikelihoodTerm term_{measurement_};
  const PoseGaussian expected_ = Gaussian(Pose2(0.5, -0.5, M_PI), 0.5 * covariance_);
};

TEST_F(HeadingNearPi, CircularMeanStaysAtPi) {
  GaussianParticleFilter filter(MonteCarloOptions());
  const UpdateResult result = filter.Update(prior_, prior_, {&term_});
  ASSERT_GE(result.effective_sample_size, kMinEssFraction * kMonteCarloSamples);
  EXPECT_TRUE(PosesNear(expected_.mean, result.posterior.mean, 0.01, 0.002));
  EXPECT_TRUE(MatchesWithinMonteCarloError(expected_, result.posterior, result.effective_sample_size));
}

TEST_F(HeadingNearPi, ProposalAcrossTheWrapGivesTheSamePosterior) {
  GaussianParticleFilter filter(MonteCarloOptions());
  const UpdateResult result = filter.Update(prior_, measurement_, {&term_});
  ASSERT_GE(result.effective_sample_size, kMinEssFraction * kMonteCarloSamples);
  EXPECT_TRUE(MatchesWithinMonteCarloError(expected_, result.posterior, result.effective_sample_size));
}

TEST_F(HeadingNearPi, PredictAcrossTheWrapKeepsTheHeadingVariance) {
  GaussianParticleFilter filter(MonteCarloOptions());
  const PoseGaussian increment = Gaussian(Pose2(0.0, 0.0, 0.02), 1e-6 * Eigen::Matrix3d::Identity());
  const PoseGaussian predicted = filter.Predict(prior_, increment);
  EXPECT_TRUE(MatchesWithinMonteCarloError(Compose(prior_, increment), predicted, kMonteCarloSamples));
}

class Determinism : public ::testing::Test {
 protected:
  UpdateResult Run(std::uint64_t seed) const {
    GaussianParticleFilterOptions options;
    options.seed = seed;
    GaussianParticleFilter filter(options);
    const PoseGaussian prior = filter.Predict(previous_, increment_);
    return filter.Update(prior, measurement_, {&term_});
  }
  static bool SameBits(const PoseGaussian& a, const PoseGaussian& b) {
    const Eigen::Vector3d va = a.mean.vector(), vb = b.mean.vector();
    return std::memcmp(va.data(), vb.data(), sizeof(double) * 3) == 0 &&
           std::memcmp(a.covariance.data(), b.covariance.data(), sizeof(double) * 9) == 0;
  }

  const PoseGaussian previous_ = Gaussian(Pose2(1.0, 2.0, 0.3), Covariance({0.1, 0.1, 0.05}, 0.1, 0.0, 0.0));
  const PoseGaussian increment_ = Gaussian(Pose2(0.5, 0.0, 0.1), Covariance({0.05, 0.02, 0.02}, 0.0, 0.0, 0.0));
  const PoseGaussian measurement_ = Gaussian(Pose2(1.5, 2.2, 0.4), Covariance({0.05, 0.05, 0.02}, 0.0, 0.0, 0.0));
  const GaussianLikelihoodTerm term_{measurement_};
};

TEST_F(Determinism, SameSeedGivesIdenticalBits) {
  const UpdateResult a = Run(42), b = Run(42);
  EXPECT_TRUE(SameBits(a.posterior, b.posterior));
  EXPECT_EQ(a.effective_sample_size, b.effective_sample_size);
  EXPECT_EQ(a.max_log_weight, b.max_log_weight);
}

TEST_F(Determinism, DifferentSeedGivesDifferentPosterior) {
  EXPECT_FALSE(SameBits(Run(42).posterior, Run(43).posterior));
}

TEST_F(Determinism, SequenceAdvancesWithEveryCall) {
  GaussianParticleFilter filter;
  const UpdateResult first = filter.Update(previous_, measurement_, {&term_});
  const UpdateResult second = filter.Update(previous_, measurement_, {&term_});
  EXPECT_FALSE(SameBits(first.posterior, second.posterior));
}

TEST(GaussianParticleFilterUpdate, ImpossibleEverywhereLeavesThePriorAndSaysSo) {
  const PoseGaussian prior = Gaussian(Pose2(1.0, 2.0, 0.3), Covariance({0.1, 0.1, 0.05}, 0.1, 0.0, 0.0));
  const auto impossible = MakeTerm([](const Pose2&) { return -kInf; });
  const auto not_a_number = MakeTerm([](const Pose2&) { return std::nan(""); });
  for (const LikelihoodTerm* term :
       {static_cast<const LikelihoodTerm*>(&impossible), static_cast<const LikelihoodTerm*>(&not_a_number)}) {
    GaussianParticleFilter filter;
    const UpdateResult result = filter.Update(prior, prior, {term});
    EXPECT_TRUE(result.degenerate);
    EXPECT_TRUE(result.low_effective_sample_size);
    EXPECT_EQ(result.effective_sample_size, 0.0);
    EXPECT_EQ(result.max_log_weight, -kInf);
    EXPECT_EQ(result.posterior.mean.vector(), prior.mean.vector());
    EXPECT_EQ(result.posterior.covariance, prior.covariance);
  }
}

TEST(GaussianParticleFilterUpdate, NanSamplesAreDroppedNotPropagated) {
  // NaN wherever x < 1 (half the prior): those samples get no weight, the rest keep theirs.
  const PoseGaussian prior = Gaussian(Pose2(1.0, 0.0, 0.0), 0.01 * Eigen::Matrix3d::Identity());
  const auto half = MakeTerm([](const Pose2& x) { return x.x() < 1.0 ? std::nan("") : 0.0; });
  GaussianParticleFilter filter(MonteCarloOptions());
  const UpdateResult result = filter.Update(prior, prior, {&half});
  ASSERT_FALSE(result.degenerate);
  EXPECT_TRUE(result.posterior.covariance.allFinite());
  // Half-normal: mean 1 + σ sqrt(2/π) = 1.0798, about half the samples effective.
  EXPECT_NEAR(result.posterior.mean.x(), 1.0 + 0.1 * std::sqrt(2.0 / M_PI), 0.003);
  EXPECT_NEAR(result.effective_sample_size, 0.5 * kMonteCarloSamples, 0.02 * kMonteCarloSamples);
}

TEST(GaussianParticleFilterUpdate, FlatTermKeepsEqualWeights) {
  const PoseGaussian prior = Gaussian(Pose2(1.0, 2.0, 0.3), Covariance({0.1, 0.1, 0.05}, 0.1, 0.0, 0.0));
  const auto flat = MakeTerm([](const Pose2&) { return 0.0; });
  GaussianParticleFilter filter;
  const UpdateResult result = filter.Update(prior, prior, {&flat});
  EXPECT_NEAR(result.effective_sample_size, filter.options().sample_count, 1e-9);
  EXPECT_NEAR(result.max_log_weight, 0.0, 1e-12);
  EXPECT_FALSE(result.low_effective_sample_size);
}

TEST(GaussianParticleFilterUpdate, SharpMeasurementReportsLowEffectiveSampleSize) {
  const PoseGaussian prior = Gaussian(Pose2(), 0.04 * Eigen::Matrix3d::Identity());
  const GaussianLikelihoodTerm sharp(Gaussian(Pose2(), 1e-8 * Eigen::Matrix3d::Identity()));
  GaussianParticleFilter filter;
  const UpdateResult result = filter.Update(prior, prior, {&sharp});
  EXPECT_FALSE(result.degenerate);
  EXPECT_LT(result.effective_sample_size, 0.1 * filter.options().sample_count);
  EXPECT_TRUE(result.low_effective_sample_size);
  const Eigen::LLT<Eigen::Matrix3d> llt(result.posterior.covariance);
  EXPECT_EQ(llt.info(), Eigen::Success);  // collapsed weights still give a definite covariance
  EXPECT_EQ(result.posterior.covariance, result.posterior.covariance.transpose());
}

TEST(GaussianParticleFilterUpdate, RejectsBadInputs) {
  const PoseGaussian prior = Gaussian(Pose2(), 0.04 * Eigen::Matrix3d::Identity());
  PoseGaussian indefinite = prior;
  indefinite.covariance(2, 2) = -0.01;
  PoseGaussian not_finite = prior;
  not_finite.covariance(0, 1) = std::nan("");
  GaussianParticleFilter filter;
  EXPECT_THROW(filter.Update(prior, prior, {nullptr}), std::invalid_argument);
  EXPECT_THROW(filter.Update(indefinite, prior, {}), std::invalid_argument);
  EXPECT_THROW(filter.Update(prior, not_finite, {}), std::invalid_argument);
  EXPECT_THROW(filter.Predict(prior, indefinite), std::invalid_argument);
}

TEST(GaussianParticleFilterOptions, ConstructorNamesTheInvalidField) {
  const auto expect_rejected = [](GaussianParticleFilterOptions options, const std::string& field) {
    try {
      GaussianParticleFilter filter(options);
      ADD_FAILURE() << field << " was accepted";
    } catch (const std::invalid_argument& error) {
      EXPECT_NE(std::string(error.what()).find(field), std::string::npos) << error.what();
    }
  };
  GaussianParticleFilterOptions options;
  options.sample_count = 1;
  expect_rejected(options, "sample_count");
  options = {};
  options.proposal_scale = 0.0;
  expect_rejected(options, "proposal_scale");
  options.proposal_scale = std::nan("");
  expect_rejected(options, "proposal_scale");
  options = {};
  options.min_effective_sample_fraction = 1.5;
  expect_rejected(options, "min_effective_sample_fraction");
  EXPECT_NO_THROW(GaussianParticleFilter(GaussianParticleFilterOptions{}));
}

TEST(GaussianLikelihoodTerm, IsTheLogDensityWithTheHeadingWrapped) {
  const Eigen::Matrix3d r = Covariance({0.1, 0.2, 0.05}, 0.3, 0.0, 0.0);
  const GaussianLikelihoodTerm term(Gaussian(Pose2(1.0, 2.0, M_PI - 0.01), r));
  const double log_normalizer = -0.5 * std::log(std::pow(2.0 * M_PI, 3) * r.determinant());
  EXPECT_NEAR(term.LogLikelihood(Pose2(1.0, 2.0, M_PI - 0.01)), log_normalizer, 1e-12);
  // θ = −π + 0.01 is 0.02 rad from the measurement, not 2π − 0.02.
  const Eigen::Vector3d d(0.05, -0.1, -0.02);
  const double expected = log_normalizer - 0.5 * d.dot(r.inverse() * d);
  EXPECT_NEAR(term.LogLikelihood(Pose2(0.95, 2.1, -M_PI + 0.01)), expected, 1e-9);
  EXPECT_EQ(term.name(), "gaussian_pose");
}

TEST(GaussianLikelihoodTerm, RejectsACovarianceThatIsNotPositiveDefinite) {
  EXPECT_THROW(GaussianLikelihoodTerm(Gaussian(Pose2(), Eigen::Matrix3d::Zero())), std::invalid_argument);
  EXPECT_THROW(GaussianLikelihoodTerm(Gaussian(Pose2(), Eigen::Vector3d(1.0, -1.0, 1.0).asDiagonal())),
               std::invalid_argument);
}

}  // namespace
}  // namespace raslam::gpf
