#include "raslam/gpf/gaussian_particle_filter.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "gaussian_density.hpp"

namespace raslam::gpf {
namespace {

using internal::CovarianceFactor;
using internal::Difference;
using internal::FactorCovariance;
using internal::WrapAngle;

constexpr double kInfinity = std::numeric_limits<double>::infinity();

const GaussianParticleFilterOptions& Validated(const GaussianParticleFilterOptions& options) {
  if (options.sample_count < 2) throw std::invalid_argument("GaussianParticleFilterOptions.sample_count must be >= 2");
  if (!(options.proposal_scale > 0.0) || !std::isfinite(options.proposal_scale))
    throw std::invalid_argument("GaussianParticleFilterOptions.proposal_scale must be finite and > 0");
  if (!(options.min_effective_sample_fraction >= 0.0 && options.min_effective_sample_fraction <= 1.0))
    throw std::invalid_argument("GaussianParticleFilterOptions.min_effective_sample_fraction must be in [0, 1]");
  return options;
}

void RequireFiniteMean(const PoseGaussian& gaussian, const char* what) {
  if (!gaussian.mean.vector().allFinite()) throw std::invalid_argument(std::string(what) + ": mean is not finite");
}

/// Gaussian of weighted poses (weights summing to 1): weighted mean of x, y; circular mean of θ,
/// atan2(Σ w sin θ, Σ w cos θ); covariance Σ w d dᵀ with d the difference from the mean, heading
/// wrapped; then the diagonal floor.
PoseGaussian FitGaussian(const std::vector<Pose2>& samples, const std::vector<double>& weights) {
  const std::size_t n = samples.size();
  double mean_x = 0.0, mean_y = 0.0, sum_sin = 0.0, sum_cos = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double w = weights[i];
    mean_x += w * samples[i].x();
    mean_y += w * samples[i].y();
    sum_sin += w * std::sin(samples[i].theta());
    sum_cos += w * std::cos(samples[i].theta());
  }
  PoseGaussian fitted;
  fitted.mean = Pose2(mean_x, mean_y, std::atan2(sum_sin, sum_cos));
  double xx = 0.0, xy = 0.0, xt = 0.0, yy = 0.0, yt = 0.0, tt = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double w = weights[i];
    const double dx = samples[i].x() - mean_x;
    const double dy = samples[i].y() - mean_y;
    const double dt = WrapAngle(samples[i].theta() - fitted.mean.theta());
    xx += w * dx * dx;
    xy += w * dx * dy;
    xt += w * dx * dt;
    yy += w * dy * dy;
    yt += w * dy * dt;
    tt += w * dt * dt;
  }
  fitted.covariance << xx + internal::kCovarianceFloor, xy, xt,  //
      xy, yy + internal::kCovarianceFloor, yt,                   //
      xt, yt, tt + internal::kCovarianceFloor;
  return fitted;
}

/// x = μ + S z, z ~ N(0, I), the heading wrapped by Pose2. Draws are sequenced explicitly so the
/// order does not depend on the compiler's argument evaluation order.
template <typename Normal>
Pose2 Draw(const Pose2& mean, const Eigen::Matrix3d& sqrt_covariance, Normal&& normal) {
  const double z0 = normal();
  const double z1 = normal();
  const double z2 = normal();
  const Eigen::Vector3d d = sqrt_covariance * Eigen::Vector3d(z0, z1, z2);
  return {mean.x() + d.x(), mean.y() + d.y(), mean.theta() + d.z()};
}

}  // namespace

GaussianParticleFilter::GaussianParticleFilter(const GaussianParticleFilterOptions& options)
    : options_(Validated(options)), engine_(options.seed) {
  samples_.reserve(static_cast<std::size_t>(options_.sample_count));
  weights_.reserve(static_cast<std::size_t>(options_.sample_count));
}

// Marsaglia's polar method, each engine output split into the two 32-bit uniforms of one trial
// (half the engine calls; the engine is a large part of a call's cost). std::normal_distribution is not used because
// its algorithm is implementation-defined: this keeps one seed one sequence on every standard library.
double GaussianParticleFilter::StandardNormal() {
  if (has_spare_normal_) {
    has_spare_normal_ = false;
    return spare_normal_;
  }
  constexpr double kToUnit = 0x1.0p-31;  // [0, 2^32) -> [0, 2)
  double u, v, s;
  do {
    const std::uint64_t bits = engine_();
    u = static_cast<double>(bits >> 32) * kToUnit - 1.0;
    v = static_cast<double>(bits & 0xffffffffu) * kToUnit - 1.0;
    s = u * u + v * v;
  } while (s >= 1.0 || s == 0.0);
  const double factor = std::sqrt(-2.0 * std::log(s) / s);
  spare_normal_ = v * factor;
  has_spare_normal_ = true;
  return u * factor;
}

PoseGaussian GaussianParticleFilter::Predict(const PoseGaussian& posterior_previous, const PoseGaussian& increment) {
  RequireFiniteMean(posterior_previous, "GaussianParticleFilter::Predict: posterior_previous");
  RequireFiniteMean(increment, "GaussianParticleFilter::Predict: increment");
  const CovarianceFactor previous =
      FactorCovariance(posterior_previous.covariance, "GaussianParticleFilter::Predict: posterior_previous");
  const CovarianceFactor motion = FactorCovariance(increment.covariance, "GaussianParticleFilter::Predict: increment");
  const auto normal = [this] { return StandardNormal(); };

  const std::size_t n = static_cast<std::size_t>(options_.sample_count);
  samples_.resize(n);
  weights_.assign(n, 1.0 / static_cast<double>(n));
  for (std::size_t i = 0; i < n; ++i) {
    // Kotecha & Djurić 2003, time update, steps 1-2: x_{k-1} ~ N(x̂_{k-1}, P_{k-1}), then
    // x_k ~ p(x_k | x_{k-1}, u_k), here x_{k-1} ∘ u with u ~ N(μ_u, Σ_u).
    const Pose2 map_from_previous = Draw(posterior_previous.mean, previous.sqrt_covariance, normal);
    const Pose2 previous_from_robot = Draw(increment.mean, motion.sqrt_covariance, normal);
    samples_[i] = map_from_previous * previous_from_robot;
  }
  // Time update, step 3: x̂⁻_k and P⁻_k as the sample mean and covariance (equal weights 1/N).
  return FitGaussian(samples_, weights_);
}

UpdateResult GaussianParticleFilter::Update(const PoseGaussian& prior, const PoseGaussian& proposal,
                                            const std::vector<const LikelihoodTerm*>& terms) {
  for (std::size_t t = 0; t < terms.size(); ++t)
    if (terms[t] == nullptr)
      throw std::invalid_argument("GaussianParticleFilter::Update: terms[" + std::to_string(t) + "] is null");
  RequireFiniteMean(prior, "GaussianParticleFilter::Update: prior");
  RequireFiniteMean(proposal, "GaussianParticleFilter::Update: proposal");
  const CovarianceFactor prior_factor = FactorCovariance(prior.covariance, "GaussianParticleFilter::Update: prior");
  const CovarianceFactor proposal_factor =
      FactorCovariance(options_.proposal_scale * proposal.covariance, "GaussianParticleFilter::Update: proposal");
  // log N(x; prior) − log N(x; proposal) = −½ d_pᵀ P⁻¹ d_p + ½ d_qᵀ Q⁻¹ d_q + this (2π cancels).
  const double log_determinant_ratio = 0.5 * (proposal_factor.log_determinant - prior_factor.log_determinant);
  const auto normal = [this] { return StandardNormal(); };

  const std::size_t n = static_cast<std::size_t>(options_.sample_count);
  samples_.resize(n);
  weights_.resize(n);
  double max_log_weight = -kInfinity;
  for (std::size_t i = 0; i < n; ++i) {
    // Kotecha & Djurić 2003, measurement update, step 1: x^(j) ~ π(x | z), the proposal.
    // Antithetic pairs: every odd sample mirrors the one before it through the proposal mean,
    // so the draws' own scatter cancels in the weighted mean where the weights are even.
    Pose2 sample;
    if (options_.antithetic && i % 2 == 1) {
      const Eigen::Vector3d d = Difference(samples_[i - 1], proposal.mean);
      sample = Pose2::FromVector(proposal.mean.vector() - d);
    } else {
      sample = Draw(proposal.mean, proposal_factor.sqrt_covariance, normal);
    }
    samples_[i] = sample;
    // Step 2: w^(j) = p(z | x^(j)) N(x^(j); x̂⁻, P⁻) / π(x^(j) | z), in the log domain.
    double log_weight = 0.0;
    for (const LikelihoodTerm* term : terms) {
      log_weight += term->LogLikelihood(sample);
      if (log_weight == -kInfinity) break;
    }
    if (log_weight != -kInfinity) {
      const Eigen::Vector3d d_prior = Difference(sample, prior.mean);
      const Eigen::Vector3d d_proposal = Difference(sample, proposal.mean);
      log_weight += -0.5 * d_prior.dot(prior_factor.information * d_prior) +
                    0.5 * d_proposal.dot(proposal_factor.information * d_proposal) + log_determinant_ratio;
    }
    if (!(log_weight < kInfinity)) log_weight = -kInfinity;  // NaN or +inf: dropped
    weights_[i] = log_weight;
    if (log_weight > max_log_weight) max_log_weight = log_weight;
  }

  UpdateResult result;
  if (max_log_weight == -kInfinity) {
    result.posterior = prior;
    result.effective_sample_size = 0.0;
    result.max_log_weight = -kInfinity;
    result.low_effective_sample_size = true;
    result.degenerate = true;
    return result;
  }
  // Step 3: normalise, by log-sum-exp.
  double sum = 0.0;
  for (double& w : weights_) {
    w = std::exp(w - max_log_weight);
    sum += w;
  }
  double sum_squares = 0.0;
  for (double& w : weights_) {
    w /= sum;
    sum_squares += w * w;
  }
  // Step 4: x̂_k and P_k as the weighted mean and covariance; no resampling.
  result.posterior = FitGaussian(samples_, weights_);
  result.effective_sample_size = 1.0 / sum_squares;
  result.max_log_weight = max_log_weight;
  result.low_effective_sample_size =
      result.effective_sample_size < options_.min_effective_sample_fraction * static_cast<double>(n);
  return result;
}

}  // namespace raslam::gpf
