#include "raslam/grid/occupancy_grid.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <mutex>
#include <new>
#include <sstream>
#include <stdexcept>
#include <string>

#if defined(__linux__)
#include <sys/mman.h>
#endif

#include "raslam/core/require.hpp"

namespace raslam::grid {
namespace {

constexpr unsigned kTreeDepth = 16;   // octomap::OcTree's fixed depth
constexpr int kKeyOffset = 32768;     // its tree_max_val: key = cell + 32768
constexpr unsigned kBlockDepth = 12;  // the depth of the nodes kept per block
constexpr int kBlockShift = static_cast<int>(kTreeDepth - kBlockDepth);
constexpr int kBlockCells = 1 << kBlockShift;  // 16 x 16 cells per block
constexpr int kMinGrowthCells = 64;

int FloorDiv(int value, int divisor) { return value >= 0 ? value / divisor : -((-value + divisor - 1) / divisor); }

constexpr const char* kOptions = "OccupancyGridOptions";

bool OpenUnit(double p) { return p > 0.0 && p < 1.0; }  // false for NaN

const OccupancyGridOptions& Validated(const OccupancyGridOptions& o) {
  RequireOption(kOptions, o.resolution_meters > 0.0 && std::isfinite(o.resolution_meters), "resolution_meters",
                "positive and finite");
  RequireOption(kOptions, OpenUnit(o.hit_probability) && o.hit_probability > 0.5, "hit_probability", "in (0.5, 1)");
  RequireOption(kOptions, OpenUnit(o.miss_probability) && o.miss_probability < 0.5, "miss_probability", "in (0, 0.5)");
  RequireOption(kOptions, OpenUnit(o.clamp_min_probability) && o.clamp_min_probability < 0.5, "clamp_min_probability",
                "in (0, 0.5)");
  RequireOption(kOptions, OpenUnit(o.clamp_max_probability) && o.clamp_max_probability > 0.5, "clamp_max_probability",
                "in (0.5, 1)");
  RequireOption(kOptions, o.occupied_probability > 0.5 && o.occupied_probability < o.clamp_max_probability,
                "occupied_probability", "in (0.5, clamp_max_probability)");
  RequireOption(kOptions, o.free_probability < 0.5 && o.free_probability > o.clamp_min_probability, "free_probability",
                "in (clamp_min_probability, 0.5)");
  RequireOption(kOptions, o.max_range_meters > 0.0 && std::isfinite(o.max_range_meters), "max_range_meters",
                "positive and finite");
  RequireOption(kOptions, o.no_return_free_range_meters >= 0.0 && o.no_return_free_range_meters <= o.max_range_meters,
                "no_return_free_range_meters", "in [0, max_range_meters]");
  RequireOption(kOptions, o.likelihood_max_distance_meters > 0.0 && std::isfinite(o.likelihood_max_distance_meters),
                "likelihood_max_distance_meters", "positive and finite");
  // The laser must fit somewhere: beams and the distance field's margin inside the key range.
  const double reach_cells = (o.max_range_meters + 2.0 * o.likelihood_max_distance_meters) / o.resolution_meters;
  RequireOption(kOptions, reach_cells < kKeyOffset / 2, "max_range_meters",
                "below 16384 x resolution_meters, with 2 x likelihood_max_distance_meters added");
  return o;
}

// Fresh memory is paid for page by page on first touch, which makes growing a large window slow;
// arrays of 2 MB or more ask Linux for transparent huge pages (512 times fewer faults).
template <typename T>
struct LargeArrayAllocator {
  using value_type = T;
  LargeArrayAllocator() = default;
  template <typename U>
  LargeArrayAllocator(const LargeArrayAllocator<U>&) {}

  T* allocate(std::size_t n) {
    std::size_t bytes = n * sizeof(T);
    void* memory = nullptr;
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    constexpr std::size_t kHugePage = std::size_t{2} << 20;
    if (bytes >= kHugePage) {
      bytes = (bytes + kHugePage - 1) / kHugePage * kHugePage;
      memory = std::aligned_alloc(kHugePage, bytes);
      if (memory != nullptr) ::madvise(memory, bytes, MADV_HUGEPAGE);
    }
#endif
    if (memory == nullptr) memory = std::malloc(bytes);
    if (memory == nullptr) throw std::bad_alloc();
    return static_cast<T*>(memory);
  }
  void deallocate(T* p, std::size_t) { std::free(p); }
  friend bool operator==(const LargeArrayAllocator&, const LargeArrayAllocator&) { return true; }
  friend bool operator!=(const LargeArrayAllocator&, const LargeArrayAllocator&) { return false; }
};

template <typename T>
using LargeArray = std::vector<T, LargeArrayAllocator<T>>;

// An OcTree with the options' resolution, sensor model, clamping and occupancy threshold.
std::unique_ptr<octomap::OcTree> NewTree(const OccupancyGridOptions& o) {
  auto tree = std::make_unique<octomap::OcTree>(o.resolution_meters);
  tree->setProbHit(o.hit_probability);
  tree->setProbMiss(o.miss_probability);
  tree->setClampingThresMin(o.clamp_min_probability);
  tree->setClampingThresMax(o.clamp_max_probability);
  tree->setOccupancyThres(o.occupied_probability);
  return tree;
}

constexpr std::uint8_t kObserved = 1;  // some scan updated the cell
constexpr std::uint8_t kTouched = 2;   // the current scan already updates the cell

}  // namespace

struct OccupancyGrid::Beam {
  Eigen::Vector2d direction;
  int end_cx;
  int end_cy;
  bool hit;
};

struct OccupancyGrid::Arrays {
  // One entry per cell of bounds_, row-major from (min_cx, min_cy).
  LargeArray<float> log_odds;
  LargeArray<std::uint8_t> flags;
  LargeArray<float> distance_meters;

  /// The cells within the truncation distance of a centre, as one run of cells per row:
  /// row k spans dx in [-half_width[k], half_width[k]] at dy = row_dy[k], with the distances of
  /// its cells at row_distances[row_first[k] ...].
  std::vector<int> row_dy;
  std::vector<int> row_half_width;
  std::vector<std::size_t> row_first;
  std::vector<float> row_distances;

  // Scratch of InsertScan, kept to avoid reallocation.
  std::vector<Beam> beams;
  std::vector<std::size_t> hit_cells;
  std::vector<std::size_t> free_cells;
  std::vector<std::size_t> became_occupied;
  std::vector<std::size_t> stopped_occupied;
  std::vector<std::size_t> sites;

  std::mutex tree_mutex;  ///< tree() brings the tree up to date under it
};

OccupancyGrid::OccupancyGrid(const OccupancyGridOptions& options)
    : options_(Validated(options)),
      inverse_resolution_(1.0 / options_.resolution_meters),
      max_distance_meters_(static_cast<float>(options_.likelihood_max_distance_meters)),
      tree_(NewTree(options_)) {
  hit_log_odds_ = tree_->getProbHitLog();
  miss_log_odds_ = tree_->getProbMissLog();
  occupied_log_odds_ = tree_->getOccupancyThresLog();
  clamp_min_log_odds_ = tree_->getClampingThresMinLog();
  clamp_max_log_odds_ = tree_->getClampingThresMaxLog();
  free_log_odds_ = octomap::logodds(options_.free_probability);

  const double max_distance = options_.likelihood_max_distance_meters;
  field_radius_cells_ = static_cast<int>(std::floor(max_distance * inverse_resolution_ + 1e-9));
  margin_cells_ = 2 * field_radius_cells_ + 2;
  arrays_ = std::make_unique<Arrays>();
  for (int dy = -field_radius_cells_; dy <= field_radius_cells_; ++dy) {
    int half_width = -1;
    for (int dx = -field_radius_cells_; dx <= field_radius_cells_; ++dx) {
      const double distance = options_.resolution_meters * std::hypot(dx, dy);
      if (distance > max_distance * (1.0 + 1e-9)) continue;
      half_width = std::max(half_width, std::abs(dx));
    }
    if (half_width < 0) continue;
    arrays_->row_dy.push_back(dy);
    arrays_->row_half_width.push_back(half_width);
    arrays_->row_first.push_back(arrays_->row_distances.size());
    for (int dx = -half_width; dx <= half_width; ++dx) {
      const double distance = options_.resolution_meters * std::hypot(dx, dy);
      arrays_->row_distances.push_back(static_cast<float>(std::min(distance, max_distance)));
    }
  }
  const double reach_cells = std::ceil(options_.max_range_meters * inverse_resolution_) + 2.0;
  max_origin_cells_ = (kKeyOffset - 1) - margin_cells_ - kBlockCells - reach_cells;
}

void OccupancyGrid::Clear() {
  tree_->clear();
  tree_stale_ = false;
  Arrays& a = *arrays_;
  std::fill(a.log_odds.begin(), a.log_odds.end(), 0.0f);
  std::fill(a.flags.begin(), a.flags.end(), std::uint8_t{0});
  std::fill(a.distance_meters.begin(), a.distance_meters.end(), max_distance_meters_);
  known_ = CellBox{};
  scans_inserted_ = 0;
  occupied_cells_ = 0;
}

OccupancyGrid::~OccupancyGrid() = default;
OccupancyGrid::OccupancyGrid(OccupancyGrid&&) noexcept = default;

Eigen::Vector2i OccupancyGrid::CellOf(const Eigen::Vector2d& point_map) const {
  return {static_cast<int>(std::floor(point_map.x() * inverse_resolution_)),
          static_cast<int>(std::floor(point_map.y() * inverse_resolution_))};
}

Eigen::Vector2d OccupancyGrid::CellCenter(int cx, int cy) const {
  return {(cx + 0.5) * options_.resolution_meters, (cy + 0.5) * options_.resolution_meters};
}

Eigen::Vector2d OccupancyGrid::CellCorner(int cx, int cy) const {
  return {cx * options_.resolution_meters, cy * options_.resolution_meters};
}

octomap::OcTreeKey OccupancyGrid::KeyOf(int cx, int cy) {
  return octomap::OcTreeKey(static_cast<octomap::key_type>(cx + kKeyOffset),
                            static_cast<octomap::key_type>(cy + kKeyOffset),
                            static_cast<octomap::key_type>(kKeyOffset));
}

std::size_t OccupancyGrid::IndexOfCell(int cx, int cy) const {
  return static_cast<std::size_t>(cy - bounds_.min_cy) * static_cast<std::size_t>(bounds_.width) +
         static_cast<std::size_t>(cx - bounds_.min_cx);
}

bool OccupancyGrid::IndexOf(const Eigen::Vector2d& point_map, std::size_t* index) const {
  const double fx = std::floor(point_map.x() * inverse_resolution_) - bounds_.min_cx;
  const double fy = std::floor(point_map.y() * inverse_resolution_) - bounds_.min_cy;
  if (!(fx >= 0.0 && fx < bounds_.width && fy >= 0.0 && fy < bounds_.height)) return false;
  *index = static_cast<std::size_t>(fy) * static_cast<std::size_t>(bounds_.width) + static_cast<std::size_t>(fx);
  return true;
}

Occupancy OccupancyGrid::Classify(float log_odds) const {
  if (IsOccupied(log_odds)) return Occupancy::kOccupied;
  if (log_odds < free_log_odds_) return Occupancy::kFree;
  return Occupancy::kUnknown;
}

double OccupancyGrid::LogOdds(int cx, int cy) const {
  return bounds_.Contains(cx, cy) ? arrays_->log_odds[IndexOfCell(cx, cy)] : 0.0;
}

bool OccupancyGrid::Observed(int cx, int cy) const {
  return bounds_.Contains(cx, cy) && (arrays_->flags[IndexOfCell(cx, cy)] & kObserved) != 0;
}

Occupancy OccupancyGrid::CellOccupancy(int cx, int cy) const {
  return bounds_.Contains(cx, cy) ? Classify(arrays_->log_odds[IndexOfCell(cx, cy)]) : Occupancy::kUnknown;
}

Occupancy OccupancyGrid::At(const Eigen::Vector2d& point_map) const {
  std::size_t index = 0;
  return IndexOf(point_map, &index) ? Classify(arrays_->log_odds[index]) : Occupancy::kUnknown;
}

bool OccupancyGrid::IsSeenFree(const Eigen::Vector2d& point_map, double max_log_odds, int radius_cells) const {
  if (!point_map.allFinite()) return false;
  const double fx = std::floor(point_map.x() * inverse_resolution_) - bounds_.min_cx;
  const double fy = std::floor(point_map.y() * inverse_resolution_) - bounds_.min_cy;
  if (!(fx - radius_cells >= 0.0 && fx + radius_cells < bounds_.width && fy - radius_cells >= 0.0 &&
        fy + radius_cells < bounds_.height))
    return false;
  const int cx = static_cast<int>(fx), cy = static_cast<int>(fy);
  const float* log_odds = arrays_->log_odds.data();
  for (int y = cy - radius_cells; y <= cy + radius_cells; ++y) {
    const std::size_t row = static_cast<std::size_t>(y) * static_cast<std::size_t>(bounds_.width);
    for (int x = cx - radius_cells; x <= cx + radius_cells; ++x)
      if (log_odds[row + static_cast<std::size_t>(x)] > max_log_odds) return false;
  }
  return true;
}

double OccupancyGrid::DistanceToObstacleMeters(const Eigen::Vector2d& point_map) const {
  std::size_t index = 0;
  return IndexOf(point_map, &index) ? arrays_->distance_meters[index] : max_distance_meters_;
}

double OccupancyGrid::EndpointDistanceMeters(const Eigen::Vector2d& point_map, Eigen::Vector2d* gradient) const {
  if (gradient) gradient->setZero();
  if (!point_map.allFinite()) return max_distance_meters_;
  // Cell centres sit at (i + 0.5) r; (x0, y0) is the centre below and left of the point.
  const double fx = point_map.x() * inverse_resolution_ - 0.5;
  const double fy = point_map.y() * inverse_resolution_ - 0.5;
  const double x0 = std::floor(fx), y0 = std::floor(fy);
  const double tx = fx - x0, ty = fy - y0;
  const int cx = static_cast<int>(x0) - bounds_.min_cx, cy = static_cast<int>(y0) - bounds_.min_cy;
  double d00, d10, d01, d11;
  if (cx >= 0 && cy >= 0 && cx + 1 < bounds_.width && cy + 1 < bounds_.height) {
    // All four centres inside the window, the common case: no check per centre.
    const float* d = arrays_->distance_meters.data() +
                     static_cast<std::size_t>(cy) * static_cast<std::size_t>(bounds_.width) +
                     static_cast<std::size_t>(cx);
    d00 = d[0], d10 = d[1];
    d01 = d[bounds_.width], d11 = d[bounds_.width + 1];
  } else {
    const auto at = [&](int dx, int dy) -> double {
      const int x = cx + dx, y = cy + dy;
      if (x < 0 || y < 0 || x >= bounds_.width || y >= bounds_.height) return max_distance_meters_;
      return arrays_->distance_meters[static_cast<std::size_t>(y) * static_cast<std::size_t>(bounds_.width) +
                                      static_cast<std::size_t>(x)];
    };
    d00 = at(0, 0), d10 = at(1, 0), d01 = at(0, 1), d11 = at(1, 1);
  }
  const double truncation = max_distance_meters_;
  if (d00 >= truncation && d10 >= truncation && d01 >= truncation && d11 >= truncation) return max_distance_meters_;
  if (gradient) {
    gradient->x() = ((1 - ty) * (d10 - d00) + ty * (d11 - d01)) * inverse_resolution_;
    gradient->y() = ((1 - tx) * (d01 - d00) + tx * (d11 - d10)) * inverse_resolution_;
  }
  return (1 - tx) * (1 - ty) * d00 + tx * (1 - ty) * d10 + (1 - tx) * ty * d01 + tx * ty * d11;
}

double OccupancyGrid::ScanLogLikelihood(const Points& points_robot, const Pose2& map_from_robot, double sigma_meters,
                                        double huber_meters) const {
  if (!(sigma_meters > 0.0) || !std::isfinite(sigma_meters)) {
    throw std::invalid_argument("OccupancyGrid::ScanLogLikelihood: sigma_meters must be positive");
  }
  if (!(huber_meters > 0.0)) {
    throw std::invalid_argument("OccupancyGrid::ScanLogLikelihood: huber_meters must be positive");
  }
  const double c = std::cos(map_from_robot.theta());
  const double s = std::sin(map_from_robot.theta());
  double sum_squared = 0.0;
  for (const Eigen::Vector2f& p : points_robot) {
    const double distance =
        EndpointDistanceMeters(endpoint_model::Place(p, c, s, map_from_robot.x(), map_from_robot.y()));
    sum_squared += endpoint_model::TwiceHuberLoss(distance, huber_meters);
  }
  return -sum_squared / (2.0 * sigma_meters * sigma_meters);
}

namespace {

// Throws std::invalid_argument when `map_from_laser` or the scan's angles are not finite, and
// std::out_of_range when the laser lies more than `max_origin_cells` cells from the origin on
// either axis.
void RequireInsertable(const LaserScan& scan, const Pose2& map_from_laser, double inverse_resolution,
                       double max_origin_cells, double resolution_meters) {
  if (!std::isfinite(map_from_laser.x()) || !std::isfinite(map_from_laser.y()) ||
      !std::isfinite(map_from_laser.theta())) {
    throw std::invalid_argument("OccupancyGrid::InsertScan: map_from_laser is not finite");
  }
  if (!std::isfinite(scan.angle_min_radians) || !std::isfinite(scan.angle_increment_radians)) {
    throw std::invalid_argument("OccupancyGrid::InsertScan: scan angles are not finite");
  }
  const Eigen::Vector2d origin = map_from_laser.translation();
  const Eigen::Vector2d origin_cells = origin * inverse_resolution;
  if (std::abs(origin_cells.x()) > max_origin_cells || std::abs(origin_cells.y()) > max_origin_cells) {
    std::ostringstream message;
    message << "OccupancyGrid::InsertScan: laser at (" << origin.x() << ", " << origin.y()
            << ") m is outside the mappable square of +-" << max_origin_cells * resolution_meters << " m";
    throw std::out_of_range(message.str());
  }
}

// Calls visit(direction_map, length_meters, hit) for each beam of `scan` that updates cells, in
// beam order. A range in (0, max_range_meters) is a hit at that length; NaN, a no-return reading
// and a range at or beyond max_range_meters are misses of no_return_free_range_meters (none
// when that is 0); other ranges are skipped.
template <typename Visit>
void ForEachBeam(const LaserScan& scan, const Pose2& map_from_laser, const OccupancyGridOptions& options, Visit visit) {
  for (std::size_t i = 0; i < scan.ranges_meters.size(); ++i) {
    const double range = scan.ranges_meters[i];
    double length = range;
    bool hit = true;
    if (std::isnan(range) || (scan.no_return_range_meters > 0.0 && range >= scan.no_return_range_meters) ||
        range >= options.max_range_meters) {
      length = options.no_return_free_range_meters;
      hit = false;
    } else if (!(range > 0.0)) {
      continue;
    }
    if (!(length > 0.0)) continue;
    const double angle =
        map_from_laser.theta() + scan.angle_min_radians + static_cast<double>(i) * scan.angle_increment_radians;
    visit(Eigen::Vector2d(std::cos(angle), std::sin(angle)), length, hit);
  }
}

// The smallest box holding `a` and `b`; `a` may be empty.
CellBox Union(const CellBox& a, const CellBox& b) {
  if (a.empty()) return b;
  const int x0 = std::min(a.min_cx, b.min_cx);
  const int y0 = std::min(a.min_cy, b.min_cy);
  const int x1 = std::max(a.max_cx(), b.max_cx());
  const int y1 = std::max(a.max_cy(), b.max_cy());
  return {x0, y0, x1 - x0 + 1, y1 - y0 + 1};
}

}  // namespace

void OccupancyGrid::InsertScan(const LaserScan& scan, const Pose2& map_from_laser) {
  RequireInsertable(scan, map_from_laser, inverse_resolution_, max_origin_cells_, options_.resolution_meters);
  ++scans_inserted_;
  if (journaling_) journal_.push_back({scan, map_from_laser});

  // The beams' end cells, and the box of cells the scan reaches.
  Arrays& a = *arrays_;
  const Eigen::Vector2d origin = map_from_laser.translation();
  const Eigen::Vector2d origin_cells = origin * inverse_resolution_;
  const int origin_cx = static_cast<int>(std::floor(origin_cells.x()));
  const int origin_cy = static_cast<int>(std::floor(origin_cells.y()));
  int min_cx = origin_cx, max_cx = origin_cx, min_cy = origin_cy, max_cy = origin_cy;
  a.beams.clear();
  ForEachBeam(scan, map_from_laser, options_, [&](const Eigen::Vector2d& direction, double length, bool hit) {
    const Eigen::Vector2i end = CellOf(origin + length * direction);
    a.beams.push_back({direction, end.x(), end.y(), hit});
    min_cx = std::min(min_cx, end.x());
    max_cx = std::max(max_cx, end.x());
    min_cy = std::min(min_cy, end.y());
    max_cy = std::max(max_cy, end.y());
  });
  if (a.beams.empty()) return;
  const CellBox scan_box{min_cx, min_cy, max_cx - min_cx + 1, max_cy - min_cy + 1};
  EnsureCovers({min_cx - margin_cells_, min_cy - margin_cells_, scan_box.width + 2 * margin_cells_,
                scan_box.height + 2 * margin_cells_});

  // Hits first, so that a cell that ends one beam and lies on another counts as a hit only.
  a.hit_cells.clear();
  for (const Beam& beam : a.beams) {
    if (!beam.hit) continue;
    const std::size_t index = IndexOfCell(beam.end_cx, beam.end_cy);
    if ((a.flags[index] & kTouched) != 0) continue;
    a.flags[index] |= kTouched;
    a.hit_cells.push_back(index);
  }
  a.free_cells.clear();
  for (const Beam& beam : a.beams) CastFreeCells(origin_cells, beam);

  a.became_occupied.clear();
  a.stopped_occupied.clear();
  for (const std::size_t index : a.hit_cells) ApplyUpdate(index, true);
  for (const std::size_t index : a.free_cells) ApplyUpdate(index, false);
  for (const std::size_t index : a.hit_cells) a.flags[index] = kObserved;
  for (const std::size_t index : a.free_cells) a.flags[index] = kObserved;
  if (!defer_distance_field_) UpdateDistanceField();
  known_ = Union(known_, scan_box);
}

// Amanatides & Woo's traversal in cell units, from the laser to the cell before the end cell.
// Stepping an axis only while it has not reached the end cell's coordinate makes the walk end at
// the end cell after exactly |Δcx| + |Δcy| steps, whatever the rounding.
void OccupancyGrid::CastFreeCells(const Eigen::Vector2d& origin_cells, const Beam& beam) {
  constexpr double kInfinity = std::numeric_limits<double>::infinity();
  int cx = static_cast<int>(std::floor(origin_cells.x()));
  int cy = static_cast<int>(std::floor(origin_cells.y()));
  const int step_x = beam.end_cx > cx ? 1 : (beam.end_cx < cx ? -1 : 0);
  const int step_y = beam.end_cy > cy ? 1 : (beam.end_cy < cy ? -1 : 0);
  const double dx = std::abs(beam.direction.x());
  const double dy = std::abs(beam.direction.y());
  double delta_x = kInfinity, next_x = kInfinity, delta_y = kInfinity, next_y = kInfinity;
  if (step_x != 0 && dx > 0.0) {
    delta_x = 1.0 / dx;
    next_x = (step_x > 0 ? cx + 1 - origin_cells.x() : origin_cells.x() - cx) * delta_x;
  }
  if (step_y != 0 && dy > 0.0) {
    delta_y = 1.0 / dy;
    next_y = (step_y > 0 ? cy + 1 - origin_cells.y() : origin_cells.y() - cy) * delta_y;
  }
  const std::ptrdiff_t row_step = static_cast<std::ptrdiff_t>(step_y) * bounds_.width;
  std::ptrdiff_t index = static_cast<std::ptrdiff_t>(IndexOfCell(cx, cy));
  std::uint8_t* flags = arrays_->flags.data();
  const float* log_odds = arrays_->log_odds.data();
  std::vector<std::size_t>& free_cells = arrays_->free_cells;
  for (int steps = std::abs(beam.end_cx - cx) + std::abs(beam.end_cy - cy); steps > 0; --steps) {
    // A cell at the lower clamp stays there under a miss (ApplyUpdate's early abort) and is
    // observed already: nothing to update, nothing to mark.
    if ((flags[index] & kTouched) == 0 && log_odds[index] > clamp_min_log_odds_) {
      flags[index] |= kTouched;
      free_cells.push_back(static_cast<std::size_t>(index));
    }
    if (cy == beam.end_cy || (cx != beam.end_cx && next_x < next_y)) {
      cx += step_x;
      index += step_x;
      next_x += delta_x;
    } else {
      cy += step_y;
      index += row_step;
      next_y += delta_y;
    }
  }
}

octomap::OcTreeNode* OccupancyGrid::LeafOf(octomap::OcTree& tree, std::vector<octomap::OcTreeNode*>& block_nodes,
                                           int cx, int cy) const {
  const std::size_t block = static_cast<std::size_t>((cy - bounds_.min_cy) >> kBlockShift) *
                                static_cast<std::size_t>(bounds_.width >> kBlockShift) +
                            static_cast<std::size_t>((cx - bounds_.min_cx) >> kBlockShift);
  const octomap::OcTreeKey key = KeyOf(cx, cy);
  octomap::OcTreeNode*& block_node = block_nodes[block];
  if (block_node == nullptr) {
    // A zero update creates the root and the path without changing any value.
    tree.updateNode(key, 0.0f, /*lazy_eval=*/true);
    block_node = tree.search(key, kBlockDepth);
  }
  octomap::OcTreeNode* node = block_node;
  for (unsigned depth = kBlockDepth; depth < kTreeDepth; ++depth) {
    const unsigned child = octomap::computeChildIdx(key, static_cast<int>(kTreeDepth - 1 - depth));
    node = tree.nodeChildExists(node, child) ? tree.getNodeChild(node, child) : tree.createNodeChild(node, child);
  }
  return node;
}

// One leaf update as OcTree::updateNode(key, hit) makes it (OccupancyOcTreeBase::updateNodeLogOdds:
// add the update, then clamp), on the slice alone; the tree follows in SyncTree.
void OccupancyGrid::ApplyUpdate(std::size_t index, bool hit) {
  // As updateNode's early abort: a leaf already clamped in the update's direction stays as it is.
  float& value = arrays_->log_odds[index];
  const float old_value = value;
  if (hit ? old_value >= clamp_max_log_odds_ : old_value <= clamp_min_log_odds_) return;
  float new_value = old_value + (hit ? hit_log_odds_ : miss_log_odds_);
  if (new_value < clamp_min_log_odds_) {
    new_value = clamp_min_log_odds_;
  } else if (new_value > clamp_max_log_odds_) {
    new_value = clamp_max_log_odds_;
  }
  value = new_value;
  tree_stale_ = true;
  if (IsOccupied(old_value) != IsOccupied(new_value)) {
    if (IsOccupied(new_value)) {
      arrays_->became_occupied.push_back(index);
      ++occupied_cells_;
    } else {
      arrays_->stopped_occupied.push_back(index);
      --occupied_cells_;
    }
  }
}

const octomap::OcTree& OccupancyGrid::tree() const {
  const std::lock_guard<std::mutex> lock(arrays_->tree_mutex);
  if (tree_stale_) SyncTree();
  return *tree_;
}

void OccupancyGrid::SyncTree() const {
  FillTree(*tree_);
  tree_stale_ = false;
}

std::unique_ptr<octomap::OcTree> OccupancyGrid::BuildTree() const {
  std::unique_ptr<octomap::OcTree> tree = NewTree(options_);
  FillTree(*tree);
  return tree;
}

// The tree from the slice: a leaf per observed cell holding its log-odds, inner nodes the maximum
// of their children; the same tree that updating every leaf and its ancestors scan by scan builds.
void OccupancyGrid::FillTree(octomap::OcTree& tree) const {
  tree.clear();
  const Arrays& a = *arrays_;
  // Per block of 16 x 16 cells (the window is aligned to blocks), its node at depth 12.
  std::vector<octomap::OcTreeNode*> block_nodes(
      static_cast<std::size_t>(bounds_.width >> kBlockShift) * static_cast<std::size_t>(bounds_.height >> kBlockShift),
      nullptr);
  for (std::size_t index = 0; index < a.flags.size(); ++index) {
    if ((a.flags[index] & kObserved) == 0) continue;
    const int cx = bounds_.min_cx + static_cast<int>(index % static_cast<std::size_t>(bounds_.width));
    const int cy = bounds_.min_cy + static_cast<int>(index / static_cast<std::size_t>(bounds_.width));
    LeafOf(tree, block_nodes, cx, cy)->setLogOdds(a.log_odds[index]);
  }
  tree.updateInnerOccupancy();
}

// Cells that stopped being occupied: reset their disc to the truncation distance, then splat
// every occupied cell that can reach the disc again. Cells that became occupied: splat them.
void OccupancyGrid::UpdateDistanceField() {
  Arrays& a = *arrays_;
  const std::ptrdiff_t width = bounds_.width;
  if (!a.stopped_occupied.empty()) {
    for (const std::size_t index : a.stopped_occupied) {
      float* center = a.distance_meters.data() + index;
      for (std::size_t k = 0; k < a.row_dy.size(); ++k) {
        float* row = center + a.row_dy[k] * width - a.row_half_width[k];
        std::fill_n(row, 2 * a.row_half_width[k] + 1, max_distance_meters_);
      }
    }
    a.sites.clear();
    const std::ptrdiff_t reach = 2 * static_cast<std::ptrdiff_t>(field_radius_cells_);
    for (const std::size_t index : a.stopped_occupied) {
      const std::ptrdiff_t center = static_cast<std::ptrdiff_t>(index);
      for (std::ptrdiff_t dy = -reach; dy <= reach; ++dy) {
        const std::ptrdiff_t first = center + dy * width - reach;
        const float* row = a.log_odds.data() + first;
        for (std::ptrdiff_t dx = 0; dx <= 2 * reach; ++dx) {
          if (IsOccupied(row[dx])) a.sites.push_back(static_cast<std::size_t>(first + dx));
        }
      }
    }
    std::sort(a.sites.begin(), a.sites.end());
    a.sites.erase(std::unique(a.sites.begin(), a.sites.end()), a.sites.end());
    for (const std::size_t index : a.sites) Splat(index);
  }
  for (const std::size_t index : a.became_occupied) Splat(index);
}

void OccupancyGrid::InsertScans(const std::vector<PlacedScan>& scans) {
  const bool deferred = defer_distance_field_;
  defer_distance_field_ = true;
  try {
    for (const PlacedScan& placed : scans) {
      if (placed.scan == nullptr) throw std::invalid_argument("OccupancyGrid::InsertScans: null scan");
      InsertScan(*placed.scan, placed.map_from_laser);
    }
  } catch (...) {
    defer_distance_field_ = deferred;
    if (!deferred) RecomputeDistanceField();
    throw;
  }
  defer_distance_field_ = deferred;
  if (!deferred) RecomputeDistanceField();
}

void OccupancyGrid::DeferDistanceField(bool deferred) {
  const bool was = defer_distance_field_;
  defer_distance_field_ = deferred;
  if (was && !deferred) RecomputeDistanceField();
}

void OccupancyGrid::StartJournal() { journaling_ = true; }

std::vector<OccupancyGrid::JournalEntry> OccupancyGrid::TakeJournal() {
  std::vector<JournalEntry> taken;
  taken.swap(journal_);
  return taken;
}

void OccupancyGrid::StopJournal() {
  journaling_ = false;
  journal_.clear();
}

void OccupancyGrid::Swap(OccupancyGrid& other) {
  const OccupancyGridOptions& a = options_;
  const OccupancyGridOptions& b = other.options_;
  if (a.resolution_meters != b.resolution_meters || a.hit_probability != b.hit_probability ||
      a.miss_probability != b.miss_probability || a.clamp_min_probability != b.clamp_min_probability ||
      a.clamp_max_probability != b.clamp_max_probability || a.occupied_probability != b.occupied_probability ||
      a.free_probability != b.free_probability || a.max_range_meters != b.max_range_meters ||
      a.no_return_free_range_meters != b.no_return_free_range_meters ||
      a.likelihood_max_distance_meters != b.likelihood_max_distance_meters)
    throw std::invalid_argument("OccupancyGrid::Swap: the grids were made with different options");
  std::swap(tree_, other.tree_);
  std::swap(arrays_, other.arrays_);
  std::swap(bounds_, other.bounds_);
  std::swap(known_, other.known_);
  std::swap(scans_inserted_, other.scans_inserted_);
  std::swap(occupied_cells_, other.occupied_cells_);
  std::swap(defer_distance_field_, other.defer_distance_field_);
  std::swap(journaling_, other.journaling_);
  std::swap(journal_, other.journal_);
  std::swap(tree_stale_, other.tree_stale_);
}

void OccupancyGrid::Restore(const std::vector<CellValue>& cells) {
  if (!known_.empty()) throw std::logic_error("OccupancyGrid::Restore: the grid already holds cells");
  if (cells.empty()) return;
  int x0 = cells.front().cx, x1 = x0, y0 = cells.front().cy, y1 = y0;
  const int limit = kKeyOffset - margin_cells_ - kBlockCells;
  for (const CellValue& cell : cells) {
    if (!std::isfinite(cell.log_odds))
      throw std::invalid_argument("OccupancyGrid::Restore: a cell's log-odds is not finite");
    if (std::abs(cell.cx) >= limit || std::abs(cell.cy) >= limit) {
      std::ostringstream message;
      message << "OccupancyGrid::Restore: cell (" << cell.cx << ", " << cell.cy << ") is outside the square of +-"
              << limit << " cells the grid can hold";
      throw std::out_of_range(message.str());
    }
    x0 = std::min(x0, cell.cx);
    x1 = std::max(x1, cell.cx);
    y0 = std::min(y0, cell.cy);
    y1 = std::max(y1, cell.cy);
  }
  const CellBox box{x0, y0, x1 - x0 + 1, y1 - y0 + 1};
  EnsureCovers({x0 - margin_cells_, y0 - margin_cells_, box.width + 2 * margin_cells_, box.height + 2 * margin_cells_});
  Arrays& a = *arrays_;
  for (const CellValue& cell : cells) {
    const std::size_t index = IndexOfCell(cell.cx, cell.cy);
    const float value = std::clamp(cell.log_odds, clamp_min_log_odds_, clamp_max_log_odds_);
    if ((a.flags[index] & kObserved) != 0 && IsOccupied(a.log_odds[index])) --occupied_cells_;
    a.log_odds[index] = value;
    a.flags[index] = kObserved;
    if (IsOccupied(value)) ++occupied_cells_;
  }
  tree_stale_ = true;
  RecomputeDistanceField();
  known_ = box;
}

void OccupancyGrid::RecomputeDistanceField() {
  Arrays& a = *arrays_;
  std::fill(a.distance_meters.begin(), a.distance_meters.end(), max_distance_meters_);
  // Every occupied cell lies at least margin_cells_ inside the window, so its kernel fits.
  for (std::size_t index = 0; index < a.log_odds.size(); ++index)
    if (IsOccupied(a.log_odds[index])) Splat(index);
}

void OccupancyGrid::Splat(std::size_t index) {
  Arrays& a = *arrays_;
  float* center = a.distance_meters.data() + index;
  const std::ptrdiff_t width = bounds_.width;
  for (std::size_t k = 0; k < a.row_dy.size(); ++k) {
    float* row = center + a.row_dy[k] * width - a.row_half_width[k];
    const float* distances = a.row_distances.data() + a.row_first[k];
    const int count = 2 * a.row_half_width[k] + 1;
    for (int i = 0; i < count; ++i) row[i] = std::min(row[i], distances[i]);
  }
}

void OccupancyGrid::EnsureCovers(const CellBox& box) {
  if (!bounds_.empty() && bounds_.Contains(box.min_cx, box.min_cy) && bounds_.Contains(box.max_cx(), box.max_cy())) {
    return;
  }
  int x0 = box.min_cx - kMinGrowthCells, y0 = box.min_cy - kMinGrowthCells;
  int x1 = box.max_cx() + kMinGrowthCells, y1 = box.max_cy() + kMinGrowthCells;
  if (!bounds_.empty()) {
    // Grow by a quarter of the size at least, so that a robot driving off keeps copying rarely.
    const int grow_x = std::max(kMinGrowthCells, bounds_.width / 4);
    const int grow_y = std::max(kMinGrowthCells, bounds_.height / 4);
    x0 = box.min_cx < bounds_.min_cx ? box.min_cx - grow_x : bounds_.min_cx;
    y0 = box.min_cy < bounds_.min_cy ? box.min_cy - grow_y : bounds_.min_cy;
    x1 = box.max_cx() > bounds_.max_cx() ? box.max_cx() + grow_x : bounds_.max_cx();
    y1 = box.max_cy() > bounds_.max_cy() ? box.max_cy() + grow_y : bounds_.max_cy();
  }
  // Align to blocks; the key range [-32768, 32768) is itself aligned.
  x0 = std::max(-kKeyOffset, FloorDiv(x0, kBlockCells) * kBlockCells);
  y0 = std::max(-kKeyOffset, FloorDiv(y0, kBlockCells) * kBlockCells);
  x1 = std::min(kKeyOffset - 1, FloorDiv(x1, kBlockCells) * kBlockCells + kBlockCells - 1);
  y1 = std::min(kKeyOffset - 1, FloorDiv(y1, kBlockCells) * kBlockCells + kBlockCells - 1);
  const CellBox grown{x0, y0, x1 - x0 + 1, y1 - y0 + 1};

  const std::size_t cells = static_cast<std::size_t>(grown.width) * static_cast<std::size_t>(grown.height);
  Arrays& a = *arrays_;
  LargeArray<float> log_odds(cells, 0.0f);
  LargeArray<std::uint8_t> flags(cells, 0);
  LargeArray<float> distance(cells, max_distance_meters_);
  if (!bounds_.empty()) {
    const std::size_t old_width = static_cast<std::size_t>(bounds_.width);
    const std::size_t dx = static_cast<std::size_t>(bounds_.min_cx - grown.min_cx);
    const std::size_t dy = static_cast<std::size_t>(bounds_.min_cy - grown.min_cy);
    const std::size_t new_width = static_cast<std::size_t>(grown.width);
    for (std::size_t y = 0; y < static_cast<std::size_t>(bounds_.height); ++y) {
      const std::size_t from = y * old_width;
      const std::size_t to = (y + dy) * new_width + dx;
      std::copy_n(&a.log_odds[from], old_width, &log_odds[to]);
      std::copy_n(&a.flags[from], old_width, &flags[to]);
      std::copy_n(&a.distance_meters[from], old_width, &distance[to]);
    }
  }
  bounds_ = grown;
  a.log_odds = std::move(log_odds);
  a.flags = std::move(flags);
  a.distance_meters = std::move(distance);
}

}  // namespace raslam::grid
