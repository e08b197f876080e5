#include "raslam/relocalization/global_localizer.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <queue>
#include <stdexcept>
#include <string>

#include "raslam/core/require.hpp"

namespace raslam::relocalization {
namespace {

constexpr const char* kOptions = "GlobalLocalizerOptions";

const GlobalLocalizerOptions& Validated(const GlobalLocalizerOptions& o) {
  RequireOption(kOptions, o.position_step_meters > 0.0 && std::isfinite(o.position_step_meters), "position_step_meters",
                "positive");
  RequireOption(kOptions, o.heading_step_radians > 0.0 && o.heading_step_radians <= M_PI, "heading_step_radians",
                "in (0, pi]");
  RequireOption(kOptions, o.min_obstacle_distance_meters >= 0.0, "min_obstacle_distance_meters", ">= 0");
  RequireOption(kOptions, o.search_points >= 3, "search_points", ">= 3");
  RequireOption(kOptions, o.search_sigma_meters > 0.0, "search_sigma_meters", "positive");
  RequireOption(kOptions, o.hypotheses >= 1, "hypotheses", ">= 1");
  RequireOption(kOptions, o.distinct_meters >= 0.0 && o.distinct_radians >= 0.0, "distinct_meters and distinct_radians",
                ">= 0");
  RequireOption(kOptions, o.inlier_distance_meters > 0.0, "inlier_distance_meters", "positive");
  RequireOption(kOptions, o.evidence_per_frame > 0.0, "evidence_per_frame", "positive");
  RequireOption(kOptions, o.min_frames >= 1, "min_frames", ">= 1");
  RequireOption(kOptions, o.min_probability > 0.5 && o.min_probability <= 1.0, "min_probability", "in (0.5, 1]");
  RequireOption(kOptions, o.min_agreement >= 0.0 && o.min_agreement <= 1.0, "min_agreement", "in [0, 1]");
  RequireOption(kOptions, o.drop_probability >= 0.0 && o.drop_probability < 0.5, "drop_probability", "in [0, 0.5)");
  RequireOption(kOptions, o.research_interval_seconds >= 0.0, "research_interval_seconds", ">= 0");
  return o;
}

/// At most `count` points spread evenly over the scan, reordered so that every prefix is spread
/// over the whole scan too (bit-reversed order): the search judges a pose by its first points.
Points Spread(const Points& points, std::size_t count) {
  Points evenly;
  const std::size_t n = std::min(count, points.size());
  for (std::size_t i = 0; i < n; ++i) evenly.push_back(points[i * points.size() / n]);
  std::size_t bits = 0;
  while ((std::size_t{1} << bits) < n) ++bits;
  Points out;
  out.reserve(n);
  for (std::size_t i = 0; i < (std::size_t{1} << bits); ++i) {
    std::size_t reversed = 0;
    for (std::size_t b = 0; b < bits; ++b) reversed |= ((i >> b) & 1u) << (bits - 1 - b);
    if (reversed < n) out.push_back(evenly[reversed]);
  }
  return out;
}

// A pose whose first kPrefixPoints points score below kPrefixFraction of the pace the current
// k-th best pose kept over all its points is not scored further. A heuristic bound (the exact
// one, each remaining point adding at most 1, prunes little): at 0.7 the true pose of every
// test scan stays among the candidates.
constexpr std::size_t kPrefixPoints = 16;
constexpr double kPrefixFraction = 0.7;

struct Candidate {
  double score;
  Pose2 pose;
  bool operator<(const Candidate& other) const { return score > other.score; }  // min-heap on score
};

bool Distinct(const Pose2& a, const Pose2& b, double meters, double radians) {
  return (a.translation() - b.translation()).norm() > meters ||
         std::abs(NormalizeAngle(a.theta() - b.theta())) > radians;
}

// Candidate positions: the centres of a lattice of free cells of `known` away from walls.
std::vector<Eigen::Vector2d> CandidatePositions(const grid::OccupancyGrid& grid, const grid::CellBox& known,
                                                const GlobalLocalizerOptions& options) {
  const int step = std::max(1, static_cast<int>(std::lround(options.position_step_meters / grid.resolution_meters())));
  std::vector<Eigen::Vector2d> positions;
  for (int cy = known.min_cy; cy <= known.max_cy(); cy += step) {
    for (int cx = known.min_cx; cx <= known.max_cx(); cx += step) {
      if (grid.CellOccupancy(cx, cy) != grid::Occupancy::kFree) continue;
      const Eigen::Vector2d center = grid.CellCenter(cx, cy);
      if (grid.DistanceToObstacleMeters(center) < options.min_obstacle_distance_meters) continue;
      positions.push_back(center);
    }
  }
  return positions;
}

// The score of every cell, exp(−d²/2σ²) of its distance to the nearest occupied cell, in a
// dense array over the known box (cells outside it score 0): the search's one lookup per point.
struct ScoreField {
  std::vector<float> score_of_cell;  ///< row-major from the box's corner
  int width;                         ///< cells
  int height;                        ///< cells
  double origin_x;                   ///< metres, the box's corner
  double origin_y;
  double inverse_resolution;  ///< cells per metre
};

ScoreField MakeScoreField(const grid::OccupancyGrid& grid, const grid::CellBox& known, double sigma_meters) {
  const double resolution = grid.resolution_meters();
  ScoreField field;
  field.inverse_resolution = 1.0 / resolution;
  field.width = known.width;
  field.height = known.height;
  const int width = field.width, height = field.height;
  field.score_of_cell.resize(static_cast<std::size_t>(width) * static_cast<std::size_t>(height));
  const double two_sigma_squared = 2.0 * sigma_meters * sigma_meters;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const double d = grid.DistanceToObstacleMeters(grid.CellCenter(known.min_cx + x, known.min_cy + y));
      field.score_of_cell[static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)] =
          static_cast<float>(std::exp(-d * d / two_sigma_squared));
    }
  }
  field.origin_x = known.min_cx * resolution;
  field.origin_y = known.min_cy * resolution;
  return field;
}

// The score of the points `rotated` (in cells, from the field's corner) placed at
// `position_cells`, or a value <= `threshold` once they can no longer beat it (each point adds
// at most 1) or their prefix scores too little.
double ScorePlacement(const ScoreField& field, const std::vector<Eigen::Vector2d>& rotated,
                      const Eigen::Vector2d& position_cells, double threshold) {
  const int width = field.width, height = field.height;
  double score = 0.0;
  double remaining = static_cast<double>(rotated.size());
  for (std::size_t i = 0; i < rotated.size(); ++i) {
    const Eigen::Vector2d& r = rotated[i];
    const double fx = position_cells.x() + r.x(), fy = position_cells.y() + r.y();
    // Truncation is the floor here: negative coordinates are outside and skipped first.
    if (fx >= 0.0 && fy >= 0.0 && fx < width && fy < height)
      score += field.score_of_cell[static_cast<std::size_t>(fy) * static_cast<std::size_t>(width) +
                                   static_cast<std::size_t>(fx)];
    remaining -= 1.0;
    if (score + remaining <= threshold) break;
    if (i + 1 == kPrefixPoints && score < kPrefixFraction * threshold * kPrefixPoints / rotated.size()) {
      score = -1.0;
      break;
    }
  }
  return score;
}

// The best `keep` poses of the points over the positions and a full turn of headings, best
// first. They are kept in a min-heap; a pose that can no longer beat its smallest stops being
// scored.
std::vector<Candidate> BestCandidates(const Points& points, const std::vector<Eigen::Vector2d>& positions,
                                      const ScoreField& field, std::size_t keep, double heading_step_radians) {
  const double inverse_resolution = field.inverse_resolution;
  std::priority_queue<Candidate> best;
  const int headings = std::max(1, static_cast<int>(std::ceil(2.0 * M_PI / heading_step_radians)));
  std::vector<Eigen::Vector2d> rotated(points.size());
  for (int h = 0; h < headings; ++h) {
    const double theta = -M_PI + 2.0 * M_PI * h / headings;
    const double c = std::cos(theta), s = std::sin(theta);
    for (std::size_t i = 0; i < points.size(); ++i)  // in cells, from the known box's corner
      rotated[i] = Eigen::Vector2d(c * points[i].x() - s * points[i].y() - field.origin_x,
                                   s * points[i].x() + c * points[i].y() - field.origin_y) *
                   inverse_resolution;
    for (const Eigen::Vector2d& position : positions) {
      const double threshold = best.size() < keep ? -1.0 : best.top().score;
      const double score = ScorePlacement(field, rotated, position * inverse_resolution, threshold);
      if (score <= threshold) continue;
      best.push({score, Pose2(position.x(), position.y(), theta)});
      if (best.size() > keep) best.pop();
    }
  }
  std::vector<Candidate> ranked;
  while (!best.empty()) {
    ranked.push_back(best.top());
    best.pop();
  }
  std::reverse(ranked.begin(), ranked.end());  // best first
  return ranked;
}

// Up to options.hypotheses of the ranked candidates, in rank order, each distinct from those
// before it.
std::vector<Hypothesis> DistinctHypotheses(const std::vector<Candidate>& ranked,
                                           const GlobalLocalizerOptions& options) {
  std::vector<Hypothesis> hypotheses;
  for (const Candidate& candidate : ranked) {
    if (hypotheses.size() >= options.hypotheses) break;
    const bool distinct = std::all_of(hypotheses.begin(), hypotheses.end(), [&](const Hypothesis& h) {
      return Distinct(h.map_from_robot, candidate.pose, options.distinct_meters, options.distinct_radians);
    });
    if (!distinct) continue;
    Hypothesis h;
    h.map_from_robot = candidate.pose;
    hypotheses.push_back(h);
  }
  return hypotheses;
}

}  // namespace

double Hypothesis::mean_recent_agreement() const {
  if (recent_agreement.empty()) return 0.0;
  return std::accumulate(recent_agreement.begin(), recent_agreement.end(), 0.0) /
         static_cast<double>(recent_agreement.size());
}

double MapAgreement(const grid::OccupancyGrid& grid, const Points& points_robot, const Pose2& map_from_robot,
                    double inlier_distance_meters) {
  if (points_robot.empty()) return 0.0;
  const double c = std::cos(map_from_robot.theta()), s = std::sin(map_from_robot.theta());
  std::size_t inliers = 0;
  for (const Eigen::Vector2f& p : points_robot) {
    const Eigen::Vector2d q = grid::endpoint_model::Place(p, c, s, map_from_robot.x(), map_from_robot.y());
    if (grid.DistanceToObstacleMeters(q) <= inlier_distance_meters) ++inliers;
  }
  return static_cast<double>(inliers) / static_cast<double>(points_robot.size());
}

GlobalLocalizer::GlobalLocalizer(std::shared_ptr<const grid::OccupancyGrid> grid, const GlobalLocalizerOptions& options)
    : grid_(std::move(grid)), options_(Validated(options)), refiner_(options.refine) {
  if (!grid_) throw std::invalid_argument("GlobalLocalizer: the grid is null");
}

std::vector<Hypothesis> GlobalLocalizer::Search(const Points& points_robot) const {
  const grid::OccupancyGrid& grid = *grid_;
  const Points points = Spread(points_robot, options_.search_points);
  if (points.size() < 3 || grid.known_bounds().empty()) return {};
  const grid::CellBox known = grid.known_bounds();
  const std::vector<Eigen::Vector2d> positions = CandidatePositions(grid, known, options_);
  if (positions.empty()) return {};

  const ScoreField field = MakeScoreField(grid, known, options_.search_sigma_meters);
  const std::vector<Candidate> ranked =
      BestCandidates(points, positions, field, options_.hypotheses * 20, options_.heading_step_radians);
  std::vector<Hypothesis> hypotheses = DistinctHypotheses(ranked, options_);
  for (Hypothesis& h : hypotheses) {
    const grid::LikelihoodFieldMatch refined = refiner_.Match(grid, points_robot, h.map_from_robot);
    if (refined.accepted) h.map_from_robot = refined.map_from_robot;
    const double agreement = MapAgreement(grid, points_robot, h.map_from_robot, options_.inlier_distance_meters);
    h.log_weight = options_.evidence_per_frame * agreement;
    h.frames = 1;
    h.recent_agreement = {agreement};
  }
  std::stable_sort(hypotheses.begin(), hypotheses.end(),
                   [](const Hypothesis& a, const Hypothesis& b) { return a.log_weight > b.log_weight; });
  return hypotheses;
}

void GlobalLocalizer::Reset() {
  hypotheses_.clear();
  last_search_time_seconds_.reset();
}

void GlobalLocalizer::Normalize() {
  if (hypotheses_.empty()) return;
  double max_log_weight = hypotheses_.front().log_weight;
  for (const Hypothesis& h : hypotheses_) max_log_weight = std::max(max_log_weight, h.log_weight);
  double total = 0.0;
  for (Hypothesis& h : hypotheses_) {
    h.log_weight -= max_log_weight;
    total += std::exp(h.log_weight);
  }
  const double log_total = std::log(total);
  for (Hypothesis& h : hypotheses_) h.log_weight -= log_total;  // now log probabilities
  const double drop = std::log(std::max(options_.drop_probability, 1e-300));
  hypotheses_.erase(
      std::remove_if(hypotheses_.begin(), hypotheses_.end(), [&](const Hypothesis& h) { return h.log_weight < drop; }),
      hypotheses_.end());
  std::stable_sort(hypotheses_.begin(), hypotheses_.end(),
                   [](const Hypothesis& a, const Hypothesis& b) { return a.log_weight > b.log_weight; });
}

std::optional<PoseGaussian> GlobalLocalizer::Update(const Points& points_robot, const Pose2& increment,
                                                    double time_seconds) {
  const grid::OccupancyGrid& grid = *grid_;
  for (Hypothesis& h : hypotheses_) {
    h.map_from_robot = h.map_from_robot * increment;
    const grid::LikelihoodFieldMatch refined = refiner_.Match(grid, points_robot, h.map_from_robot);
    if (refined.accepted) h.map_from_robot = refined.map_from_robot;
    const double agreement = MapAgreement(grid, points_robot, h.map_from_robot, options_.inlier_distance_meters);
    h.log_weight += options_.evidence_per_frame * agreement;
    ++h.frames;
    h.recent_agreement.push_back(agreement);
    if (h.recent_agreement.size() > options_.min_frames) h.recent_agreement.erase(h.recent_agreement.begin());
  }
  // Hypotheses that converged onto one place become one (the heavier, holding both weights).
  std::stable_sort(hypotheses_.begin(), hypotheses_.end(),
                   [](const Hypothesis& a, const Hypothesis& b) { return a.log_weight > b.log_weight; });
  std::vector<Hypothesis> merged;
  for (Hypothesis& h : hypotheses_) {
    auto same = std::find_if(merged.begin(), merged.end(), [&](const Hypothesis& m) {
      return !Distinct(m.map_from_robot, h.map_from_robot, 0.1, 0.05);
    });
    if (same == merged.end()) {
      merged.push_back(std::move(h));
    } else {
      same->log_weight += std::log1p(std::exp(h.log_weight - same->log_weight));
    }
  }
  hypotheses_ = std::move(merged);
  Normalize();

  const bool any_agrees = std::any_of(hypotheses_.begin(), hypotheses_.end(), [&](const Hypothesis& h) {
    return h.mean_recent_agreement() >= options_.min_agreement;
  });
  const bool due =
      !last_search_time_seconds_ || time_seconds - *last_search_time_seconds_ >= options_.research_interval_seconds;
  if (hypotheses_.empty() || (!any_agrees && due)) {
    std::vector<Hypothesis> found = Search(points_robot);
    if (!found.empty() || hypotheses_.empty()) {
      ++searches_;
      last_search_time_seconds_ = time_seconds;
      hypotheses_ = std::move(found);
      Normalize();
    }
    return std::nullopt;
  }

  const Hypothesis& winner = hypotheses_.front();
  if (winner.frames < options_.min_frames || std::exp(winner.log_weight) < options_.min_probability ||
      winner.mean_recent_agreement() < options_.min_agreement)
    return std::nullopt;
  PoseGaussian accepted;
  accepted.mean = winner.map_from_robot;
  // The map's information about the pose, with a floor for what the refinement does not see.
  accepted.covariance = Eigen::Vector3d(0.05 * 0.05, 0.05 * 0.05, 0.02 * 0.02).asDiagonal();
  const grid::LikelihoodFieldMatch refined = refiner_.Match(grid, points_robot, winner.map_from_robot);
  if (refined.accepted) {
    const Eigen::LDLT<Eigen::Matrix3d> factor(refined.information);
    if (factor.info() == Eigen::Success && factor.isPositive() && factor.vectorD().minCoeff() > 0.0)
      accepted.covariance += factor.solve(Eigen::Matrix3d::Identity());
  }
  Reset();
  return accepted;
}

}  // namespace raslam::relocalization
