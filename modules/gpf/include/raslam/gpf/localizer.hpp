#pragma once

#include <cstddef>
#include <memory>
#include <vector>

#include "raslam/core/frame.hpp"
#include "raslam/core/pose2.hpp"
#include "raslam/gpf/feature_likelihood_term.hpp"
#include "raslam/gpf/gaussian_particle_filter.hpp"
#include "raslam/gpf/grid_likelihood_term.hpp"
#include "raslam/gpf/likelihood_term.hpp"
#include "raslam/grid/likelihood_field_matcher.hpp"
#include "raslam/grid/occupancy_grid.hpp"
#include "raslam/ramf/feature_map.hpp"

namespace raslam::gpf {

/// The Gauss-Newton search for the particle filter's proposal (grid::LikelihoodFieldMatcher):
/// it scores the scan with the grid term's sigma_meters and huber_meters, so that it finds the
/// mode of the posterior the weights describe; these are its own limits.
struct ProposalSearchOptions {
  int max_iterations = 10;
  /// Fewer usable points and the search is not attempted.
  std::size_t min_points = 20;
  /// A search that moves the pose farther than this from the start is rejected (metres, radians).
  double max_correction_meters = 0.3;
  double max_correction_radians = 0.1;
};

struct LocalizationOptions {
  GaussianParticleFilterOptions filter;
  GridLikelihoodOptions grid_term;
  ProposalSearchOptions proposal;
  /// After the filter, refine the posterior mean against the likelihood field (DESIGN step 3:
  /// "a final local refinement of the mean against the grid is allowed and must be measured").
  bool refine_mean = false;
  grid::LikelihoodFieldMatcherOptions refine;
};

/// DESIGN step 3, whole: the Gaussian particle filter's correction of one frame. Prior: the
/// previous posterior composed with u_k by sampling; proposal: the mode of prior × likelihood
/// with the inverse Hessian (first prior × grid by Gauss-Newton from the registered pose; then
/// the features, associated at that mode and its covariance, by an iterated EKF update of it),
/// or the registered pose with u_k's covariance when neither applies; weights: the grid's
/// endpoint likelihood, the features' innovations (each feature's centre conditioned on its
/// landmark's radius, ramf::FeatureMap::AsObservationOf) and the caller's own terms. Without
/// landmark matches, the correction along a held degenerate direction of the match
/// (MatchSummary::degenerate_direction_map) is taken out. Not thread-safe; frames in order.
class Localizer {
 public:
  /// Either `grid` or `features` may be null (no raw scans; no features). `extra_terms`: a
  /// program's own measurement models, weighed after the grid and the features on every frame;
  /// a term without a measurement for the frame returns the same value for every pose.
  /// Throws std::invalid_argument for a null term or an invalid option.
  Localizer(std::shared_ptr<const grid::OccupancyGrid> grid, std::shared_ptr<const ramf::FeatureMap> features,
            const LocalizationOptions& options, std::vector<std::shared_ptr<const LikelihoodTerm>> extra_terms = {});

  /// Reads the frame's previous posterior, increment, points, features and match; writes
  /// frame.map_from_robot = N(x̂_k, P_k), frame.correction and frame.feature_associations.
  /// A first frame (no previous posterior) keeps its pose: it is the map's origin.
  void Correct(Frame& frame);

 private:
  /// Moves `proposal` to the mode of prior × grid and makes it the belief, when the scan
  /// matches the grid; adds the grid term to `terms` then.
  grid::LikelihoodFieldMatch ProposeFromGrid(const Frame& frame, const PoseGaussian& prior, PoseGaussian* proposal,
                                             PoseGaussian* belief, std::vector<const LikelihoodTerm*>* terms);
  /// Associates the features at `belief`, and with matches of confirmed landmarks moves
  /// `proposal` to the mode of belief × features and adds the feature term to `terms`.
  void ProposeFromFeatures(Frame& frame, const PoseGaussian& belief, PoseGaussian* proposal,
                           std::vector<const LikelihoodTerm*>* terms);

  std::shared_ptr<const grid::OccupancyGrid> grid_;
  std::shared_ptr<const ramf::FeatureMap> features_;
  const LocalizationOptions options_;
  GaussianParticleFilter filter_;
  std::unique_ptr<GridLikelihoodTerm> grid_term_;
  FeatureLikelihoodTerm feature_term_;
  grid::LikelihoodFieldMatcher proposer_;
  grid::LikelihoodFieldMatcher refiner_;
  std::vector<std::shared_ptr<const LikelihoodTerm>> extra_terms_;
};

}  // namespace raslam::gpf
