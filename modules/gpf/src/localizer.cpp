#include "raslam/gpf/localizer.hpp"

#include <stdexcept>
#include <utility>

#include <Eigen/LU>

namespace raslam::gpf {
namespace {

/// The proposal's matcher minimises −log(prior × grid term): the term's σ and Huber threshold,
/// the rest as set.
grid::LikelihoodFieldMatcherOptions ProposerOptions(const LocalizationOptions& options) {
  grid::LikelihoodFieldMatcherOptions proposer;
  proposer.max_iterations = options.proposal.max_iterations;
  proposer.sigma_meters = options.grid_term.sigma_meters;
  proposer.huber_meters = options.grid_term.huber_meters;
  proposer.min_points = options.proposal.min_points;
  proposer.max_correction_meters = options.proposal.max_correction_meters;
  proposer.max_correction_radians = options.proposal.max_correction_radians;
  return proposer;
}

/// `corrected` with the component of its correction along the match's degenerate direction
/// taken out; unchanged when the match had none.
Pose2 HoldDegenerateAxis(const MatchSummary& match, const Pose2& registered, const Pose2& corrected) {
  const Eigen::Vector2d& axis = match.degenerate_direction_map;
  if (axis.isZero()) return corrected;
  const Eigen::Vector2d held =
      corrected.translation() - axis * axis.dot(corrected.translation() - registered.translation());
  return Pose2(held.x(), held.y(), corrected.theta());
}

}  // namespace

Localizer::Localizer(std::shared_ptr<const grid::OccupancyGrid> grid, std::shared_ptr<const ramf::FeatureMap> features,
                     const LocalizationOptions& options, std::vector<std::shared_ptr<const LikelihoodTerm>> extra_terms)
    : grid_(std::move(grid)),
      features_(std::move(features)),
      options_(options),
      filter_(options.filter),
      proposer_(ProposerOptions(options)),
      refiner_(options.refine),
      extra_terms_(std::move(extra_terms)) {
  if (grid_) grid_term_ = std::make_unique<GridLikelihoodTerm>(grid_, options.grid_term);
  for (const auto& term : extra_terms_)
    if (!term) throw std::invalid_argument("gpf::Localizer: a null likelihood term");
}

void Localizer::Correct(Frame& frame) {
  frame.correction = CorrectionSummary{};
  frame.feature_associations.assign(frame.features.size(), -1);
  if (!frame.previous_map_from_robot) return;  // the first pose is the map origin, exactly
  const PoseGaussian prior = filter_.Predict(*frame.previous_map_from_robot, frame.increment);
  // The proposal starts as the registered pose with u_k's uncertainty. The grid term moves it to
  // the mode of prior × grid (a Laplace approximation: Gauss-Newton mode, inverse Hessian); the
  // feature term then moves that to the mode of prior × grid × features. Features come second
  // so that they are associated at the grid's pose, with its much smaller uncertainty.
  std::vector<const LikelihoodTerm*> terms;
  PoseGaussian proposal = RegisteredPose(frame);
  PoseGaussian belief = prior;  // the posterior of the terms applied so far
  const grid::LikelihoodFieldMatch mode = ProposeFromGrid(frame, prior, &proposal, &belief, &terms);
  ProposeFromFeatures(frame, belief, &proposal, &terms);
  frame.correction.attempted = true;
  frame.correction.map_matched = !terms.empty();
  for (const auto& term : extra_terms_) terms.push_back(term.get());
  frame.correction.failure = mode.failure;
  if (terms.empty()) {  // nothing to weigh: the prior stands
    frame.map_from_robot = prior;
    return;
  }
  const UpdateResult update = filter_.Update(prior, proposal, terms);
  frame.map_from_robot = update.posterior;
  frame.correction.effective_sample_size = update.effective_sample_size;
  frame.correction.low_effective_sample_size = update.low_effective_sample_size;
  if (options_.refine_mean && grid_) {
    const grid::LikelihoodFieldMatch match = refiner_.Match(*grid_, frame.points_robot, frame.map_from_robot.mean);
    if (match.accepted) frame.map_from_robot.mean = match.map_from_robot;
  }
  if (feature_term_.matches().empty())
    frame.map_from_robot.mean = HoldDegenerateAxis(frame.match, RegisteredPose(frame).mean, frame.map_from_robot.mean);
}

grid::LikelihoodFieldMatch Localizer::ProposeFromGrid(const Frame& frame, const PoseGaussian& prior,
                                                      PoseGaussian* proposal, PoseGaussian* belief,
                                                      std::vector<const LikelihoodTerm*>* terms) {
  grid::LikelihoodFieldMatch mode;
  if (!grid_term_) return mode;
  grid_term_->SetScan(frame.points_robot);
  mode = proposer_.Match(*grid_, grid_term_->points(), proposal->mean, &prior);
  // A scan that does not match the map (after a gap, in a part not mapped yet) says nothing
  // the grid term could weigh: particles spread over a wide prior, weighed against unknown
  // cells, would pick a pose far off.
  if (mode.accepted) {
    proposal->mean = mode.map_from_robot;
    proposal->covariance = mode.information.inverse();
    *belief = *proposal;
    terms->push_back(grid_term_.get());
  }
  return mode;
}

void Localizer::ProposeFromFeatures(Frame& frame, const PoseGaussian& belief, PoseGaussian* proposal,
                                    std::vector<const LikelihoodTerm*>* terms) {
  feature_term_.SetMatches({});  // no frame inherits the matches of the one before
  if (!features_ || frame.features.empty()) return;
  frame.feature_associations = features_->Associate(frame.features, belief);
  FeatureLikelihoodTerm::Matches matches;
  for (std::size_t i = 0; i < frame.features.size(); ++i) {
    const long a = frame.feature_associations[i];
    if (a < 0) continue;
    const ramf::Landmark& landmark = features_->landmarks()[static_cast<std::size_t>(a)];
    if (!landmark.confirmed()) continue;
    const FeatureObservation o = ramf::FeatureMap::AsObservationOf(frame.features[i], landmark);
    FeatureMatch m;
    m.observed_robot = o.center_robot;
    m.observation_covariance = o.covariance;
    m.landmark_map = landmark.position;
    m.landmark_covariance = landmark.covariance;
    matches.push_back(m);
  }
  feature_term_.SetMatches(std::move(matches));
  if (!feature_term_.matches().empty()) {
    *proposal = feature_term_.Mode(belief);
    terms->push_back(&feature_term_);
  }
}

}  // namespace raslam::gpf
