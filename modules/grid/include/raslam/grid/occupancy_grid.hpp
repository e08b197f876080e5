#pragma once

#include <octomap/OcTree.h>

#include <Eigen/Core>
#include <Eigen/StdVector>
#include <cstddef>
#include <limits>
#include <memory>
#include <vector>

#include "raslam/core/frame.hpp"
#include "raslam/core/pose2.hpp"

namespace raslam::grid {

struct OccupancyGridOptions {
  double resolution_meters = 0.05;      ///< cell side, also the OcTree resolution
  double hit_probability = 0.7;         ///< inverse sensor model at a beam's endpoint, in (0.5, 1)
  double miss_probability = 0.4;        ///< along a beam before its endpoint, in (0, 0.5)
  double clamp_min_probability = 0.12;  ///< in (0, 0.5)
  double clamp_max_probability = 0.97;  ///< in (0.5, 1)
  /// Cells at or above this are occupied (slice, likelihood field, exports, OcTree threshold);
  /// in (0.5, clamp_max_probability).
  double occupied_probability = 0.65;
  /// Cells below this are free; in (clamp_min_probability, 0.5). Between the two: unknown.
  double free_probability = 0.25;
  double max_range_meters = 30.0;  ///< returns at or beyond this are treated as no-returns
  /// A no-return beam clears free space this far and marks nothing occupied; 0 disables;
  /// at most max_range_meters.
  double no_return_free_range_meters = 4.0;
  double likelihood_max_distance_meters = 0.5;  ///< truncation of the distance field
};

enum class Occupancy { kUnknown, kFree, kOccupied };

/// A rectangle of cells: cx in [min_cx, min_cx + width), cy in [min_cy, min_cy + height).
struct CellBox {
  int min_cx = 0;
  int min_cy = 0;
  int width = 0;
  int height = 0;

  bool empty() const { return width <= 0 || height <= 0; }
  int max_cx() const { return min_cx + width - 1; }
  int max_cy() const { return min_cy + height - 1; }
  bool Contains(int cx, int cy) const {
    return cx >= min_cx && cy >= min_cy && cx - min_cx < width && cy - min_cy < height;
  }
};

/// The endpoint model of the likelihood field, the one grid likelihood that the particle filter
/// weighs (OccupancyGrid::ScanLogLikelihood) and the Gauss-Newton matcher maximises
/// (LikelihoodFieldMatcher): an endpoint at distance d from the nearest occupied cell has
/// log-likelihood −ρ(d)/σ², ρ the Huber loss with threshold k (Probabilistic Robotics, Table 6.3:
/// the Gaussian term of likelihood_field_range_finder_model, made robust).
namespace endpoint_model {
/// 2ρ(d) (m²): d² near the map, 2k d − k² beyond k (k = ∞: the plain Gaussian).
inline double TwiceHuberLoss(double distance_meters, double huber_meters) {
  return distance_meters <= huber_meters ? distance_meters * distance_meters
                                         : huber_meters * (2.0 * distance_meters - huber_meters);
}
/// The iteratively reweighted least-squares weight of an endpoint, ρ'(d)/d · (1/σ²).
inline double Weight(double distance_meters, double huber_meters, double inverse_variance) {
  return (distance_meters <= huber_meters ? 1.0 : huber_meters / distance_meters) * inverse_variance;
}
/// `point_robot` in the map frame at a pose with heading cosine `c`, sine `s` and position `x`, `y`.
inline Eigen::Vector2d Place(const Eigen::Vector2f& point_robot, double c, double s, double x, double y) {
  return Eigen::Vector2d(c * point_robot.x() - s * point_robot.y() + x, s * point_robot.x() + c * point_robot.y() + y);
}
}  // namespace endpoint_model

/// A 2D occupancy grid kept in an octomap::OcTree (the z = 0 layer of cells) and mirrored in a
/// dense log-odds slice, with a truncated distance field over the slice for the endpoint
/// (likelihood-field) sensor model of Thrun, Burgard & Fox, Probabilistic Robotics, §6.4.
///
/// Cells: cell (cx, cy) covers [cx·r, (cx+1)·r) × [cy·r, (cy+1)·r) in the map frame (r =
/// resolution_meters); it is the OcTree leaf with key (cx + 32768, cy + 32768, 32768), the cell
/// just above z = 0. The representable square is |cx|, |cy| < 32768 (±1638 m at 5 cm).
///
/// The slice and the distance field are updated incrementally at the cells a scan touched; the
/// tree is built from the slice when it is asked for (tree()). The tree is never pruned (in a
/// single layer no eight siblings exist).
/// Not thread-safe for concurrent InsertScan; const queries may run concurrently with each other.
class OccupancyGrid {
 public:
  using Points = std::vector<Eigen::Vector2f, Eigen::aligned_allocator<Eigen::Vector2f>>;

  /// Throws std::invalid_argument naming the offending field.
  explicit OccupancyGrid(const OccupancyGridOptions& options = {});
  ~OccupancyGrid();
  /// Moving keeps the tree's nodes where they are; a moved-from grid may only be destroyed.
  OccupancyGrid(OccupancyGrid&&) noexcept;
  OccupancyGrid(const OccupancyGrid&) = delete;
  OccupancyGrid& operator=(const OccupancyGrid&) = delete;
  OccupancyGrid& operator=(OccupancyGrid&&) = delete;

  /// Ray casts every beam of `scan` from the laser at `map_from_laser` in the z = 0 plane: the
  /// cells a beam crosses before its endpoint cell get a miss, the endpoint cell a hit. A beam
  /// whose range is NaN, at or beyond scan.no_return_range_meters (when that is > 0) or at or
  /// beyond max_range_meters is a no-return: it gets misses up to no_return_free_range_meters
  /// (the cell holding that end point excluded) and no hit. Ranges <= 0 carry no information and
  /// are skipped. Each cell gets at most one update per scan, and a hit wins over a miss.
  /// Throws std::invalid_argument for a non-finite pose or scan angles, std::out_of_range when the
  /// laser is closer than max_range_meters to the edge of the representable square.
  void InsertScan(const LaserScan& scan, const Pose2& map_from_laser);
  /// Forgets every scan: all cells unknown again, the OcTree empty (the window's memory is kept
  /// for the scans that follow). Loop closure rebuilds the map this way from corrected poses.
  void Clear();

  /// A scan and where its laser was, for InsertScans.
  struct PlacedScan {
    const LaserScan* scan = nullptr;
    Pose2 map_from_laser;
  };
  /// The scans in order, with the cells exactly as InsertScan one by one leaves them, but the
  /// likelihood field computed once at the end. Rebuilding a map from many scans this way is
  /// much faster: cells that turn occupied and free again from scan to scan would each redo their
  /// neighbourhood of the field. Throws what InsertScan throws (the field is then still
  /// consistent with the scans inserted before).
  void InsertScans(const std::vector<PlacedScan>& scans);

  /// While deferred, InsertScan and InsertScans leave the likelihood field behind (queries then
  /// see the field as it was); ending the deferral computes it once from the cells. For a grid
  /// built from many scans over time before it is read (loop closure's rebuild).
  void DeferDistanceField(bool deferred);

  /// A scan as InsertScan took it.
  struct JournalEntry {
    LaserScan scan;
    Pose2 map_from_laser;
  };
  /// From now on InsertScan also keeps a copy of each scan and its pose, until StopJournal.
  void StartJournal();
  /// The scans inserted since StartJournal or the last TakeJournal, oldest first.
  std::vector<JournalEntry> TakeJournal();
  /// Ends the journal and drops what it kept.
  void StopJournal();

  /// Exchanges everything the two grids hold (cells, field, tree, window, counts, journal).
  /// Throws std::invalid_argument unless both were made with the same options.
  void Swap(OccupancyGrid& other);

  /// A cell and its log-odds, for Restore.
  struct CellValue {
    int cx = 0;
    int cy = 0;
    float log_odds = 0.0f;
  };
  /// Fills an empty grid with saved cells (a map read back from a file, see map_io::ReadBt): each cell
  /// gets its log-odds, clamped to the options' clamping range, and counts as observed; the tree
  /// and the distance field are built once. A cell given twice keeps its last value. Throws
  /// std::logic_error unless the grid is empty (no cell known), std::invalid_argument for a
  /// non-finite log-odds, std::out_of_range for a cell too near the edge of the representable
  /// square to hold its distance field.
  void Restore(const std::vector<CellValue>& cells);

  double resolution_meters() const { return options_.resolution_meters; }
  /// The cell holding `point_map` (floor(p / r), as OcTree::coordToKey). The point must be finite
  /// and inside the representable square.
  Eigen::Vector2i CellOf(const Eigen::Vector2d& point_map) const;
  Eigen::Vector2d CellCenter(int cx, int cy) const;
  /// The lower-left corner of cell (cx, cy), metres.
  Eigen::Vector2d CellCorner(int cx, int cy) const;
  /// The OcTree key of cell (cx, cy).
  static octomap::OcTreeKey KeyOf(int cx, int cy);

  /// The dense window every per-cell array covers; it grows as scans arrive (empty before the
  /// first scan). Cells outside it are unknown.
  const CellBox& bounds() const { return bounds_; }
  /// The smallest box holding every cell any scan updated; empty before the first update.
  const CellBox& known_bounds() const { return known_; }

  /// Log-odds of cell (cx, cy); 0 for a cell never updated, inside the window or not.
  double LogOdds(int cx, int cy) const;
  /// True when some scan updated cell (cx, cy).
  bool Observed(int cx, int cy) const;
  Occupancy CellOccupancy(int cx, int cy) const;
  Occupancy At(const Eigen::Vector2d& point_map) const;

  /// True when the cell holding `point_map` and its neighbours up to `radius_cells` away
  /// (Chebyshev) all have log-odds at or below `max_log_odds`: space the map has seen free many
  /// times (each miss adds log(miss / (1 − miss)) < 0), away from any wall. False outside the
  /// window and for a non-finite point.
  bool IsSeenFree(const Eigen::Vector2d& point_map, double max_log_odds, int radius_cells) const;

  /// Euclidean distance, metres, from the centre of the cell holding `point_map` to the nearest
  /// occupied cell centre, truncated at likelihood_max_distance_meters (also returned outside the
  /// window and for non-finite points). O(1): one lookup in a dense float array.
  double DistanceToObstacleMeters(const Eigen::Vector2d& point_map) const;

  /// The endpoint model's distance at `point_map`: bilinear between the distance field at the
  /// four cell centres around the point, so that it is continuous and has a gradient (written to
  /// `gradient`, m/m, when not null). The truncation distance, gradient 0, when all four centres
  /// are at the truncation (outside the window, or far from every obstacle) or the point is not
  /// finite. Unknown cells are not special: a distance that jumps at the edge of what the map has
  /// seen would make the likelihood rugged.
  double EndpointDistanceMeters(const Eigen::Vector2d& point_map, Eigen::Vector2d* gradient = nullptr) const;

  /// log p(z | x) up to a constant under the endpoint model: −Σ ρ(d)/σ² over the scan endpoints
  /// `points_robot` placed at `map_from_robot`, d = EndpointDistanceMeters of the endpoint, ρ the
  /// Huber loss with threshold `huber_meters` (d²/2 below it, linear beyond; infinity gives the
  /// plain Gaussian Σ −d²/(2σ²)). Throws std::invalid_argument unless sigma_meters > 0 and
  /// huber_meters > 0.
  double ScanLogLikelihood(const Points& points_robot, const Pose2& map_from_robot, double sigma_meters,
                           double huber_meters = std::numeric_limits<double>::infinity()) const;

  /// The tree itself (leaf log-odds, inner nodes = max of children, clamping and thresholds set
  /// from the options). Use writeBinaryConst, not writeBinary, which prunes and thresholds it.
  /// Scans update the slice only; the first call after an update brings the tree up to date
  /// from it (one pass over the window: a leaf per observed cell, then the inner nodes). Safe to
  /// call concurrently with other const queries; the reference stays valid until the next update.
  const octomap::OcTree& tree() const;
  /// A tree of its own with what tree() would hold, for a caller that needs it once (writing
  /// map.bt) and should not keep it alive with the grid.
  std::unique_ptr<octomap::OcTree> BuildTree() const;
  const OccupancyGridOptions& options() const { return options_; }
  std::size_t scans_inserted() const { return scans_inserted_; }
  /// Cells whose occupancy is kOccupied now.
  std::size_t occupied_cells() const { return occupied_cells_; }

 private:
  struct Beam;
  struct Arrays;  // the per-cell arrays, the distance kernel and InsertScan's scratch (src/)

  bool IsOccupied(float log_odds) const { return log_odds >= occupied_log_odds_; }
  Occupancy Classify(float log_odds) const;
  /// Index into the per-cell arrays of a point in the window; false outside it or for NaN.
  bool IndexOf(const Eigen::Vector2d& point_map, std::size_t* index) const;
  std::size_t IndexOfCell(int cx, int cy) const;
  /// Grows the window (and every per-cell array) to hold `box`.
  void EnsureCovers(const CellBox& box);
  void CastFreeCells(const Eigen::Vector2d& origin_cells, const Beam& beam);
  void ApplyUpdate(std::size_t index, bool hit);
  /// The leaf of cell (cx, cy) in `tree`, made with its path when missing; `block_nodes` holds
  /// the tree's node at depth 12 per block of 16 x 16 cells of the window, null until needed.
  octomap::OcTreeNode* LeafOf(octomap::OcTree& tree, std::vector<octomap::OcTreeNode*>& block_nodes, int cx,
                              int cy) const;
  /// `tree` made anew from the slice.
  void FillTree(octomap::OcTree& tree) const;
  /// Rebuilds tree_ from the slice (tree() calls it when an update made it stale).
  void SyncTree() const;
  void UpdateDistanceField();
  /// The whole field from the occupied cells of the window.
  void RecomputeDistanceField();
  void Splat(std::size_t index);

  const OccupancyGridOptions options_;
  double inverse_resolution_;
  float hit_log_odds_;
  float miss_log_odds_;
  float occupied_log_odds_;
  float free_log_odds_;
  float clamp_min_log_odds_;
  float clamp_max_log_odds_;
  float max_distance_meters_;
  int field_radius_cells_;   ///< Chebyshev radius of the distance kernel
  int margin_cells_;         ///< the window keeps this much room around every touched cell
  double max_origin_cells_;  ///< |laser position| / resolution must not exceed this

  std::unique_ptr<octomap::OcTree> tree_;
  std::unique_ptr<Arrays> arrays_;
  CellBox bounds_;
  CellBox known_;
  std::size_t scans_inserted_ = 0;
  std::size_t occupied_cells_ = 0;
  bool defer_distance_field_ = false;  ///< inside InsertScans
  bool journaling_ = false;
  std::vector<JournalEntry> journal_;
  mutable bool tree_stale_ = false;  ///< the slice changed since the tree was last built from it
};

}  // namespace raslam::grid
