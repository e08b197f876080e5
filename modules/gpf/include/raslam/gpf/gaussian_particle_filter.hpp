#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include "raslam/core/pose2.hpp"
#include "raslam/gpf/likelihood_term.hpp"

namespace raslam::gpf {

struct GaussianParticleFilterOptions {
  /// N, the samples drawn by each Predict and each Update. At least 2.
  int sample_count = 100;
  /// Seeds the filter's std::mt19937_64 once, at construction.
  std::uint64_t seed = 1;
  /// Update samples from N(proposal mean, proposal_scale · proposal covariance); the importance
  /// correction uses the same scaled density, so any value > 0 targets the same posterior. Values
  /// above 1 cover a posterior that the proposal's covariance underestimates.
  double proposal_scale = 1.0;
  /// Update draws its samples in antithetic pairs (x, 2μ − x) around the proposal mean μ, a
  /// variance reduction for the posterior mean; the pairs have the proposal's distribution, so
  /// the estimate targets the same posterior.
  bool antithetic = true;
  /// Report only: an Update whose effective sample size is below this fraction of N sets
  /// `UpdateResult::low_effective_sample_size`. The filter never resamples. In [0, 1].
  double min_effective_sample_fraction = 0.1;
};

/// Outcome of one measurement update.
struct UpdateResult {
  /// N(x̂_k, P_k). Equals the prior when `degenerate`.
  PoseGaussian posterior;
  /// (Σw)² / Σw² of the unnormalised weights: N for equal weights, 1 when one sample holds all
  /// the weight, 0 when degenerate.
  double effective_sample_size = 0.0;
  /// Largest unnormalised log weight, Σ terms + log N(x; prior) − log N(x; proposal): low values
  /// mean the measurement fits none of the samples. −inf when degenerate.
  double max_log_weight = 0.0;
  /// effective_sample_size < min_effective_sample_fraction · N: the proposal covers the posterior
  /// poorly and the estimate is noisy.
  bool low_effective_sample_size = false;
  /// Every weight was −inf or NaN (no sample is possible under the terms): the update could not
  /// be computed and `posterior` is the prior, unchanged.
  bool degenerate = false;
};

/// The Gaussian particle filter of Kotecha & Djurić 2003 ("Gaussian particle filtering", IEEE
/// Trans. Signal Processing 51(10)) over the robot pose (x, y, θ): the belief is one Gaussian,
/// refitted to weighted samples after every step, and the samples are never resampled.
///
/// Poses are sampled as plain coordinates (x, y, θ) and composed on SE(2); headings of means are
/// circular means, and every heading difference (covariances, densities) is wrapped to (−π, π].
/// Covariances must be symmetric positive semi-definite; results are symmetric positive definite
/// (a floor of 1e-12 m², rad² is added to the diagonal).
///
/// Deterministic: the random engine is seeded from options.seed at construction and advances with
/// every call, so one seed and one sequence of calls give bit-identical results (the normal
/// deviates are generated here, not by std::normal_distribution, so this holds across standard
/// libraries too). Not thread-safe; use one filter per thread.
class GaussianParticleFilter {
 public:
  /// Throws std::invalid_argument naming the offending option.
  explicit GaussianParticleFilter(const GaussianParticleFilterOptions& options = {});

  /// Time update: the prior N(x̂⁻_k, P⁻_k) of step k from the previous posterior and the motion
  /// increment u_k ~ N(μ_u, Σ_u) (previous robot -> this robot). Draws N poses from
  /// `posterior_previous`, composes each with a draw of `increment`, and fits a Gaussian.
  /// Throws std::invalid_argument on a non-finite input or a covariance that is not positive
  /// semi-definite.
  PoseGaussian Predict(const PoseGaussian& posterior_previous, const PoseGaussian& increment);

  /// Measurement update: draws N poses from `proposal` (covariance scaled by
  /// options.proposal_scale), weights each by Σ terms' log-likelihood + log N(x; prior) −
  /// log N(x; proposal), and fits a Gaussian to the weighted samples. The proposal is typically
  /// centred on the scan-matched pose with the match covariance; `proposal` == `prior` gives the
  /// plain GPF. With no terms the posterior is the prior up to sampling error. Terms are
  /// borrowed for the call only; throws std::invalid_argument on a null term or on inputs as for
  /// Predict.
  UpdateResult Update(const PoseGaussian& prior, const PoseGaussian& proposal,
                      const std::vector<const LikelihoodTerm*>& terms);

  const GaussianParticleFilterOptions& options() const { return options_; }

 private:
  double StandardNormal();

  const GaussianParticleFilterOptions options_;
  std::mt19937_64 engine_;
  double spare_normal_ = 0.0;  ///< the polar method makes deviates in pairs
  bool has_spare_normal_ = false;
  // Buffers reused by every call, so that a call does not allocate.
  std::vector<Pose2> samples_;
  std::vector<double> weights_;
};

}  // namespace raslam::gpf
