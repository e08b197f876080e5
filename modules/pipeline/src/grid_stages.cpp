#include <cmath>
#include <stdexcept>

#include "raslam/pipeline/stages.hpp"

namespace raslam::pipeline {
namespace {

/// The registered pose with the uncertainty of u_k alone (the previous pose held fixed), in map
/// coordinates: what the scan match says about this pose, before the map has a say.
PoseGaussian RegisteredPose(const Frame& frame) {
  return Compose(PoseGaussian{frame.previous_map_from_robot->mean, Eigen::Matrix3d::Zero()},
                 frame.increment);
}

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
/// taken out (ScanMatchOptions::hold_degenerate_axis); unchanged when the match had none.
Pose2 HoldDegenerateAxis(const MatchSummary& match, const Pose2& registered, const Pose2& corrected) {
  const Eigen::Vector2d& axis = match.degenerate_direction_map;
  if (axis.isZero()) return corrected;
  const Eigen::Vector2d held =
      corrected.translation() - axis * axis.dot(corrected.translation() - registered.translation());
  return Pose2(held.x(), held.y(), corrected.theta());
}

}  // namespace

GridRefineStage::GridRefineStage(std::shared_ptr<const grid::OccupancyGrid> grid,
                                 const grid::LikelihoodFieldMatcherOptions& options)
    : Stage("grid_refine"), grid_(std::move(grid)), matcher_(options) {
  if (!grid_) throw std::invalid_argument("GridRefineStage needs a grid");
}

void GridRefineStage::ProcessFrame(Frame& frame) {
  frame.correction = CorrectionSummary{};
  if (!frame.previous_map_from_robot) return;  // the first scan defines the map
  // Along a held degenerate axis (ScanMatchOptions::hold_degenerate_axis) the likelihood field
  // is biased, and the registered pose's uncertainty there is the odometry's or the motion
  // model's: left alone.
  frame.correction.attempted = true;
  if (!frame.match.degenerate_direction_map.isZero()) {
    frame.correction.failure = "a degenerate match held along its axis: the registered pose stands";
    return;
  }
  const PoseGaussian registered = RegisteredPose(frame);
  const grid::LikelihoodFieldMatch match =
      matcher_.Match(*grid_, frame.points_robot, registered.mean, &registered);
  frame.correction.map_matched = match.accepted;
  frame.correction.failure = match.failure;
  if (match.accepted) frame.map_from_robot.mean = match.map_from_robot;
}

GpfStage::GpfStage(std::shared_ptr<const grid::OccupancyGrid> grid,
                   std::shared_ptr<const ramf::FeatureMap> features,
                   const LocalizationOptions& options,
                   std::vector<std::shared_ptr<const gpf::LikelihoodTerm>> extra_terms)
    : Stage("gpf"),
      grid_(std::move(grid)),
      features_(std::move(features)),
      options_(options),
      filter_(options.filter),
      proposer_(ProposerOptions(options)),
      refiner_(options.refine),
      extra_terms_(std::move(extra_terms)) {
  if (grid_) grid_term_ = std::make_unique<gpf::GridLikelihoodTerm>(grid_, options.grid_term);
  for (const auto& term : extra_terms_)
    if (!term) throw std::invalid_argument("GpfStage: a null likelihood term");
}

void GpfStage::ProcessFrame(Frame& frame) {
  frame.correction = CorrectionSummary{};
  frame.feature_associations.assign(frame.features.size(), -1);
  if (!frame.previous_map_from_robot) return;  // the first pose is the map origin, exactly
  const PoseGaussian prior = filter_.Predict(*frame.previous_map_from_robot, frame.increment);
  std::vector<const gpf::LikelihoodTerm*> terms;
  // The proposal starts as the registered pose with u_k's uncertainty. The grid term moves it to
  // the mode of prior × grid (a Laplace approximation: Gauss-Newton mode, inverse Hessian); the
  // feature term then moves that to the mode of prior × grid × features. Features come second
  // so that they are associated at the grid's pose, with its much smaller uncertainty: gated at
  // the prior alone (1 m/s without odometry) a wrong association pulled the pose by metres.
  PoseGaussian proposal = RegisteredPose(frame);
  PoseGaussian belief = prior;  // the posterior of the terms applied so far
  grid::LikelihoodFieldMatch mode;
  if (grid_term_) {
    grid_term_->SetScan(frame.points_robot);
    mode = proposer_.Match(*grid_, grid_term_->points(), proposal.mean, &prior);
    // A scan that does not match the map (after a gap, in a part not mapped yet) says nothing
    // the grid term could weigh: particles spread over a wide prior, weighed against unknown
    // cells, picked a pose 1.2 rad off after a 30 s gap (Faults.ThirtySecondGapWithOdometry).
    if (mode.accepted) {
      proposal.mean = mode.map_from_robot;
      proposal.covariance = mode.information.inverse();
      belief = proposal;
      terms.push_back(grid_term_.get());
    }
  }
  feature_term_.SetMatches({});  // no frame inherits the matches of the one before
  if (features_ && !frame.features.empty()) {
    frame.feature_associations = features_->Associate(frame.features, belief);
    gpf::FeatureLikelihoodTerm::Matches matches;
    for (std::size_t i = 0; i < frame.features.size(); ++i) {
      const long a = frame.feature_associations[i];
      if (a < 0) continue;
      const ramf::Landmark& landmark = features_->landmarks()[static_cast<std::size_t>(a)];
      if (!landmark.confirmed()) continue;
      const FeatureObservation o = ramf::FeatureMap::AsObservationOf(frame.features[i], landmark);
      gpf::FeatureMatch m;
      m.observed_robot = o.center_robot;
      m.observation_covariance = o.covariance;
      m.landmark_map = landmark.position;
      m.landmark_covariance = landmark.covariance;
      matches.push_back(m);
    }
    feature_term_.SetMatches(std::move(matches));
    if (!feature_term_.matches().empty()) {
      proposal = feature_term_.Mode(belief);
      terms.push_back(&feature_term_);
    }
  }
  frame.correction.attempted = true;
  frame.correction.map_matched = !terms.empty();
  for (const auto& term : extra_terms_) terms.push_back(term.get());
  frame.correction.failure = mode.failure;
  if (terms.empty()) {  // nothing to weigh: the prior stands
    frame.map_from_robot = prior;
    return;
  }
  const gpf::UpdateResult update = filter_.Update(prior, proposal, terms);
  frame.map_from_robot = update.posterior;
  frame.correction.effective_sample_size = update.effective_sample_size;
  frame.correction.low_effective_sample_size = update.low_effective_sample_size;
  if (options_.refine_mean && grid_) {
    const grid::LikelihoodFieldMatch match =
        refiner_.Match(*grid_, frame.points_robot, frame.map_from_robot.mean);
    if (match.accepted) frame.map_from_robot.mean = match.map_from_robot;
  }
  if (feature_term_.matches().empty())
    frame.map_from_robot.mean = HoldDegenerateAxis(frame.match, RegisteredPose(frame).mean, frame.map_from_robot.mean);
}

FeatureMapUpdateStage::FeatureMapUpdateStage(std::shared_ptr<ramf::FeatureMap> features)
    : Stage("feature_map_update"), features_(std::move(features)) {
  if (!features_) throw std::invalid_argument("FeatureMapUpdateStage needs a feature map");
}

void FeatureMapUpdateStage::ProcessFrame(Frame& frame) {
  if (frame.features.empty() || frame.localization == MapLocalization::kLost) return;
  // Frames before the filter (the first) or without it, and frames whose belief was replaced
  // after the filter associated (relocalization), associate here, at the final pose.
  if (frame.feature_associations.size() != frame.features.size() || frame.belief_reset)
    frame.feature_associations = features_->Associate(frame.features, frame.map_from_robot);
  features_->Update(frame.features, frame.feature_associations, frame.map_from_robot,
                    frame.robot_from_laser);
}

FeatureExtractionStage::FeatureExtractionStage(const FeatureExtractionOptions& options)
    : Stage("feature_extraction"), options_(options), extractor_(options.extractor) {}

void FeatureExtractionStage::ProcessFrame(Frame& frame) {
  if (frame.scan.ranges_meters.empty()) return;  // the source's own detections stand
  frame.features.clear();
  if (!options_.enabled) return;
  const Eigen::Matrix2d rotation = frame.robot_from_laser.rotation();
  for (FeatureObservation tree : extractor_.Extract(frame.scan)) {
    // The extractor works in the laser frame; range and bearing stay as the laser saw them.
    tree.center_robot = frame.robot_from_laser * tree.center_robot;
    tree.covariance = rotation * tree.covariance * rotation.transpose();
    tree.center_radius_covariance = rotation * tree.center_radius_covariance;
    frame.features.push_back(tree);
  }
}

MovingObjectFilterStage::MovingObjectFilterStage(std::shared_ptr<const grid::OccupancyGrid> grid,
                                                 const MovingObjectFilterOptions& options)
    : Stage("moving_object_filter"), grid_(std::move(grid)), options_(options) {
  if (!grid_) throw std::invalid_argument("MovingObjectFilterStage needs a grid");
  if (!(options.max_free_probability > 0.0 && options.max_free_probability < 0.5))
    throw std::invalid_argument("MovingObjectFilterOptions.max_free_probability must be in (0, 0.5)");
  if (options.margin_cells < 0)
    throw std::invalid_argument("MovingObjectFilterOptions.margin_cells must be >= 0");
  max_log_odds_ = std::log(options.max_free_probability / (1.0 - options.max_free_probability));
}

void MovingObjectFilterStage::ProcessFrame(Frame& frame) {
  if (!options_.enabled || grid_->scans_inserted() < options_.min_scans_in_map) return;
  if (frame.point_beams.size() != frame.points_robot.size())
    throw std::logic_error("moving_object_filter: points and beams differ in number");
  std::size_t kept = 0;
  for (std::size_t i = 0; i < frame.points_robot.size(); ++i) {
    const Eigen::Vector2d point_map = frame.map_from_robot.mean * frame.points_robot[i].cast<double>();
    if (grid_->IsSeenFree(point_map, max_log_odds_, options_.margin_cells)) {
      frame.dropped_beams.push_back(frame.point_beams[i]);
      continue;
    }
    frame.points_robot[kept] = frame.points_robot[i];
    frame.point_beams[kept] = frame.point_beams[i];
    ++kept;
  }
  frame.points_robot.resize(kept);
  frame.point_beams.resize(kept);
}

GridUpdateStage::GridUpdateStage(std::shared_ptr<grid::OccupancyGrid> grid)
    : Stage("grid_update"), grid_(std::move(grid)) {
  if (!grid_) throw std::invalid_argument("GridUpdateStage needs a grid");
}

void GridUpdateStage::ProcessFrame(Frame& frame) {
  if (frame.localization == MapLocalization::kLost) return;  // a resumed map waits for the pose in it
  // A scan without a single return is a blinded or failed laser, not open space all around:
  // inserting its no-returns would clear the walls near the robot.
  if (frame.points_robot.empty()) return;
  if (frame.dropped_beams.empty()) {
    grid_->InsertScan(frame.scan, frame.map_from_laser());
    return;
  }
  // A dropped beam becomes an invalid reading, which carries no information.
  LaserScan scan = frame.scan;
  for (const std::size_t beam : frame.dropped_beams) scan.ranges_meters[beam] = 0.0f;
  grid_->InsertScan(scan, frame.map_from_laser());
}

LoopClosureStage::LoopClosureStage(std::shared_ptr<loop_closure::MapCorrector> corrector)
    : Stage("loop_closure"), corrector_(std::move(corrector)) {
  if (!corrector_) throw std::invalid_argument("LoopClosureStage needs a map corrector");
}

void LoopClosureStage::ProcessFrame(Frame& frame) { corrector_->Update(frame); }

}  // namespace raslam::pipeline
