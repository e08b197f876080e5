#pragma once

#include <Eigen/Core>
#include <Eigen/StdVector>
#include <cstddef>
#include <memory>
#include <optional>
#include <vector>

#include "raslam/core/pose2.hpp"
#include "raslam/grid/likelihood_field_matcher.hpp"
#include "raslam/grid/occupancy_grid.hpp"

namespace raslam::relocalization {

using Points = std::vector<Eigen::Vector2f, Eigen::aligned_allocator<Eigen::Vector2f>>;

/// The fraction of `points_robot` placed at `map_from_robot` that lie within
/// `inlier_distance_meters` of an occupied cell of `grid` (the distance field's nearest-cell
/// value): how well a scan agrees with the map at a pose, in [0, 1]; 0 for no points.
double MapAgreement(const grid::OccupancyGrid& grid, const Points& points_robot, const Pose2& map_from_robot,
                    double inlier_distance_meters);

struct GlobalLocalizerOptions {
  // The search: every pose of a lattice over the map's free cells is scored against the scan.
  /// Lattice step of the candidate positions, over cells the map holds as free (metres).
  double position_step_meters = 0.2;
  /// Candidate headings, evenly spaced over the full turn (radians).
  double heading_step_radians = 0.04;
  /// Candidate positions nearer than this to an occupied cell are skipped: the robot is not
  /// inside a wall (metres).
  double min_obstacle_distance_meters = 0.15;
  /// Scan endpoints the search scores, spread evenly over the scan (count).
  std::size_t search_points = 60;
  /// The search scores a pose by Σ exp(−d²/2σ²) over its endpoints, d the distance to the
  /// nearest occupied cell: tolerant of the lattice's offsets (metres).
  double search_sigma_meters = 0.25;
  /// The best poses of a search, at least `distinct_meters` or `distinct_radians` apart, that
  /// are refined and tracked as hypotheses (count).
  std::size_t hypotheses = 40;
  double distinct_meters = 0.6;
  double distinct_radians = 0.3;

  // Tracking the hypotheses over the frames that follow.
  /// Each hypothesis is moved by the frame's increment, then refined against the likelihood
  /// field by Gauss-Newton with these options.
  grid::LikelihoodFieldMatcherOptions refine{10, 0.1, 0.1, 20, 0.5, 0.2};
  /// An endpoint within this of an occupied cell agrees with the map (MapAgreement; metres).
  double inlier_distance_meters = 0.1;
  /// A hypothesis's log-weight grows by this times its agreement each frame: the posterior odds
  /// of two hypotheses are exp(evidence × Σ agreement difference) (per frame).
  double evidence_per_frame = 20.0;
  /// A hypothesis is accepted when it has been tracked this many frames, its posterior
  /// probability among the hypotheses is at least `min_probability`, and its mean agreement over
  /// the last `min_frames` frames is at least `min_agreement`.
  std::size_t min_frames = 10;
  double min_probability = 0.99;
  double min_agreement = 0.6;
  /// Hypotheses whose probability falls below this are dropped (a fraction).
  double drop_probability = 1e-6;
  /// A new search runs when no hypothesis is left, or when none has reached `min_agreement`
  /// over the last `min_frames` frames and this long has passed since the last search (seconds
  /// of the input's time).
  double research_interval_seconds = 5.0;
};

/// One candidate pose of the robot in the map.
struct Hypothesis {
  Pose2 map_from_robot;
  double log_weight = 0.0;
  std::size_t frames = 0;                ///< frames tracked, the search's included
  std::vector<double> recent_agreement;  ///< of the last min_frames frames, oldest first
  double mean_recent_agreement() const;
};

/// Global localization in a known occupancy map (the kidnapped-robot problem): where in the map a
/// scan could have been taken, and, over the frames that follow, which of those places it was.
/// A search scores every pose of a position × heading lattice over the map's free space against
/// the scan and keeps the best distinct poses; each is refined against the likelihood field and
/// becomes a hypothesis. Every later frame moves each hypothesis by the robot's relative motion
/// (scan matching, odometry), refines it against the map and weighs it by how well the scan
/// agrees with the map there; one hypothesis is accepted when it holds nearly all the weight and
/// agrees well. A place that looks like another (two ends of a symmetric corridor) is accepted
/// only once the robot has seen what tells them apart.
class GlobalLocalizer {
 public:
  /// Throws std::invalid_argument naming the offending option, or for a null grid.
  GlobalLocalizer(std::shared_ptr<const grid::OccupancyGrid> grid, const GlobalLocalizerOptions& options = {});

  /// The best distinct poses for `points_robot` anywhere in the map, refined, best first (at most
  /// options.hypotheses). Empty when the scan has too few points or the map no free cell.
  std::vector<Hypothesis> Search(const Points& points_robot) const;

  /// Forgets every hypothesis: the next Update searches.
  void Reset();

  /// One frame of a robot whose pose is not known: moves the hypotheses by `increment` (the
  /// robot's motion since the previous Update), weighs them with `points_robot`, searches anew
  /// when none is left or none agrees (see research_interval_seconds). Returns the accepted pose,
  /// with the covariance of its refinement, when one hypothesis wins; then the hypotheses are
  /// forgotten.
  std::optional<PoseGaussian> Update(const Points& points_robot, const Pose2& increment, double time_seconds);

  const std::vector<Hypothesis>& hypotheses() const { return hypotheses_; }
  std::size_t searches() const { return searches_; }
  const GlobalLocalizerOptions& options() const { return options_; }

 private:
  void Normalize();

  std::shared_ptr<const grid::OccupancyGrid> grid_;
  const GlobalLocalizerOptions options_;
  grid::LikelihoodFieldMatcher refiner_;
  std::vector<Hypothesis> hypotheses_;
  std::size_t searches_ = 0;
  std::optional<double> last_search_time_seconds_;
};

}  // namespace raslam::relocalization
