#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>

namespace raslam::registration::internal {

/// Nearest-neighbour search over a planar cloud on a uniform grid, behind PCL's search::KdTree
/// interface so that PCL's ICP and correspondence estimation use it unchanged.
///
/// Why not PCL's KdTreeFLANN: it sends every single-point query through flann's batch search,
/// which opens an OpenMP parallel region per call; for ICP on 2D scans that overhead (futex calls)
/// took most of the run time. A grid fits the job better: every query of scan matching is gated
/// by a known distance. Queries search outward ring by ring and stop as soon as no unseen cell can
/// hold a closer point, so results are exact within the search radius (SetSearchRadius; set it to
/// the gate of the query at hand, far queries then stop early). Beyond it a k-nearest
/// query reports one sentinel neighbour (index 0, squared distance +inf), which every distance
/// gate rejects; PCL's correspondence estimation reads the first result without checking the count.
/// z is ignored. Not thread-safe (scratch buffers).
class PlanarGridSearch : public pcl::search::KdTree<pcl::PointXYZ> {
 public:
  using Ptr = std::shared_ptr<PlanarGridSearch>;

  PlanarGridSearch(double cell_meters, double search_radius_meters)
      : pcl::search::KdTree<pcl::PointXYZ>(/*sorted=*/true), cell_(cell_meters) {
    SetSearchRadius(search_radius_meters);
  }

  /// k-nearest queries are exact within this radius (radius queries within their own radius).
  void SetSearchRadius(double meters) { max_rings_ = static_cast<int>(std::ceil(meters / cell_)); }

  void setInputCloud(const PointCloudConstPtr& cloud,
                     const pcl::IndicesConstPtr& indices = pcl::IndicesConstPtr()) override {
    input_ = cloud;
    indices_ = indices;
    std::vector<int> members;
    if (indices) {
      members.assign(indices->begin(), indices->end());
    } else {
      members.resize(cloud->size());
      for (std::size_t i = 0; i < members.size(); ++i) members[i] = static_cast<int>(i);
    }
    cell_start_.clear();
    points_.clear();
    if (members.empty()) return;
    float min_x = std::numeric_limits<float>::max(), min_y = min_x;
    float max_x = std::numeric_limits<float>::lowest(), max_y = max_x;
    for (const int i : members) {
      min_x = std::min(min_x, (*cloud)[i].x);
      max_x = std::max(max_x, (*cloud)[i].x);
      min_y = std::min(min_y, (*cloud)[i].y);
      max_y = std::max(max_y, (*cloud)[i].y);
    }
    origin_x_ = min_x;
    origin_y_ = min_y;
    columns_ = static_cast<int>((max_x - min_x) / cell_) + 1;
    rows_ = static_cast<int>((max_y - min_y) / cell_) + 1;
    // Counting sort of the points by cell: cell c holds points_[cell_start_[c] .. cell_start_[c+1]).
    cell_start_.assign(static_cast<std::size_t>(columns_) * rows_ + 1, 0);
    std::vector<int> cell_of(members.size());
    for (std::size_t m = 0; m < members.size(); ++m) {
      cell_of[m] = Cell((*cloud)[members[m]].x, (*cloud)[members[m]].y);
      ++cell_start_[cell_of[m] + 1];
    }
    for (std::size_t c = 1; c < cell_start_.size(); ++c) cell_start_[c] += cell_start_[c - 1];
    points_.resize(members.size());
    std::vector<int> fill(cell_start_.begin(), cell_start_.end() - 1);
    for (std::size_t m = 0; m < members.size(); ++m) {
      const pcl::PointXYZ& p = (*cloud)[members[m]];
      points_[fill[cell_of[m]]++] = {p.x, p.y, members[m]};
    }
    ComputeEmptyRings();
  }

  int nearestKSearch(const pcl::PointXYZ& query, int k, pcl::Indices& k_indices,
                     std::vector<float>& k_sqr_distances) const override {
    best_.clear();
    if (k == 1 && !points_.empty()) {
      // The nearest point alone; of equally near ones the first visited, as the general path keeps it.
      std::pair<float, int> nearest(kInfinity, 0);
      bool found = false;
      Search(
          query,
          [&](const Entry& e, float d2) {
            if (!found || d2 < nearest.first) nearest = {d2, e.index}, found = true;
          },
          [&]() { return found ? nearest.first : kInfinity; });
      if (found) best_.push_back(nearest);
    } else if (k > 0 && !points_.empty()) {
      Search(
          query,
          [&](const Entry& e, float d2) {
            if (static_cast<int>(best_.size()) == k && d2 >= best_.back().first) return;
            const auto at = std::upper_bound(best_.begin(), best_.end(), std::make_pair(d2, e.index));
            best_.insert(at, {d2, e.index});
            if (static_cast<int>(best_.size()) > k) best_.pop_back();
          },
          [&]() { return static_cast<int>(best_.size()) == k ? best_.back().first : kInfinity; });
    }
    if (best_.empty() && k > 0) best_.emplace_back(kInfinity, 0);  // the sentinel, see above
    Copy(k_indices, k_sqr_distances);
    return static_cast<int>(k_indices.size());
  }

  int radiusSearch(const pcl::PointXYZ& query, double radius, pcl::Indices& k_indices,
                   std::vector<float>& k_sqr_distances, unsigned int max_nn = 0) const override {
    best_.clear();
    const float r2 = static_cast<float>(radius * radius);
    if (!points_.empty()) {
      const int rings = max_rings_;
      max_rings_ = std::max(rings, static_cast<int>(std::ceil(radius / cell_)));
      Search(
          query,
          [&](const Entry& e, float d2) {
            if (d2 <= r2) best_.emplace_back(d2, e.index);
          },
          [&]() { return r2; });
      max_rings_ = rings;
    }
    if (max_nn > 0 && best_.size() > max_nn) {
      std::partial_sort(best_.begin(), best_.begin() + max_nn, best_.end());
      best_.resize(max_nn);
    } else {
      std::sort(best_.begin(), best_.end());
    }
    Copy(k_indices, k_sqr_distances);
    return static_cast<int>(k_indices.size());
  }

 private:
  struct Entry {
    float x, y;
    int index;  ///< index in the input cloud
  };
  static constexpr float kInfinity = std::numeric_limits<float>::infinity();

  int Column(float x) const { return static_cast<int>(std::floor((x - origin_x_) / cell_)); }
  int Row(float y) const { return static_cast<int>(std::floor((y - origin_y_) / cell_)); }
  int Cell(float x, float y) const {
    return std::clamp(Row(y), 0, rows_ - 1) * columns_ + std::clamp(Column(x), 0, columns_ - 1);
  }

  // Visits the points of ring 0, 1, 2, ... around the query's cell; after ring r every unseen
  // point is farther than r cells plus the query's distance to its own cell's nearest side, so
  // the search stops once bound() (the squared distance that still matters) is no more than that.
  template <typename Visit, typename Bound>
  void Search(const pcl::PointXYZ& q, Visit visit, Bound bound) const {
    // In cells from the origin, as Column and Row compute them.
    const double fx = (q.x - origin_x_) / cell_, fy = (q.y - origin_y_) / cell_;
    const int column = static_cast<int>(std::floor(fx)), row = static_cast<int>(std::floor(fy));
    const double ux = fx - column, uy = fy - row;
    // In cells, kept a little short of the exact side so that rounding never cuts off a point.
    const float side = static_cast<float>(std::max(0.0, std::min({ux, 1.0 - ux, uy, 1.0 - uy}) - 1e-3));
    // Rings that hold no point change nothing: not even the stop, which needs a point found
    // (radius searches, whose bound is fixed, only keep points within it).
    for (int ring = EmptyRings(column, row); ring <= max_rings_; ++ring) {
      for (int r = row - ring; r <= row + ring; ++r) {
        if (r < 0 || r >= rows_) continue;
        const bool edge_row = (r == row - ring || r == row + ring);
        for (int c = column - ring; c <= column + ring; c += (edge_row || ring == 0) ? 1 : 2 * ring) {
          if (c < 0 || c >= columns_) continue;
          const int cell = r * columns_ + c;
          if (cell_start_[cell] == cell_start_[cell + 1]) continue;
          // A cell all of whose points lie at or beyond what still matters is passed over.
          const double gap_x = std::max(0.0, std::max(c - fx, fx - (c + 1)) - 1e-3);
          const double gap_y = std::max(0.0, std::max(r - fy, fy - (r + 1)) - 1e-3);
          if (ring > 0 && static_cast<float>((gap_x * gap_x + gap_y * gap_y) * cell_ * cell_) >= bound()) continue;
          for (int i = cell_start_[cell]; i < cell_start_[cell + 1]; ++i) {
            const float dx = points_[i].x - q.x, dy = points_[i].y - q.y;
            visit(points_[i], dx * dx + dy * dy);
          }
        }
      }
      const float reach = (static_cast<float>(ring) + side) * static_cast<float>(cell_);
      if (bound() <= reach * reach) return;
    }
  }

  // empty_rings_[cell]: the Chebyshev distance, in cells, from the cell to the nearest cell that
  // holds a point (0 for such a cell): that many rings around it are empty. Two chamfer passes.
  void ComputeEmptyRings() {
    constexpr int kFar = std::numeric_limits<std::uint16_t>::max() - 1;
    const int width = columns_;
    empty_rings_.assign(static_cast<std::size_t>(width) * rows_, kFar);
    std::uint16_t* d = empty_rings_.data();
    for (int cell = 0; cell < width * rows_; ++cell)
      if (cell_start_[cell + 1] > cell_start_[cell]) d[cell] = 0;
    const auto lower = [](std::uint16_t& here, int there) {
      if (there + 1 < here) here = static_cast<std::uint16_t>(there + 1);
    };
    for (int r = 0; r < rows_; ++r) {  // from the left and from the row below
      std::uint16_t* row = d + static_cast<std::ptrdiff_t>(r) * width;
      const std::uint16_t* before = r > 0 ? row - width : nullptr;
      for (int c = 0; c < width; ++c) {
        if (c > 0) lower(row[c], row[c - 1]);
        if (before == nullptr) continue;
        lower(row[c], before[c]);
        if (c > 0) lower(row[c], before[c - 1]);
        if (c + 1 < width) lower(row[c], before[c + 1]);
      }
    }
    for (int r = rows_ - 1; r >= 0; --r) {  // from the right and from the row above
      std::uint16_t* row = d + static_cast<std::ptrdiff_t>(r) * width;
      const std::uint16_t* after = r + 1 < rows_ ? row + width : nullptr;
      for (int c = width - 1; c >= 0; --c) {
        if (c + 1 < width) lower(row[c], row[c + 1]);
        if (after == nullptr) continue;
        lower(row[c], after[c]);
        if (c + 1 < width) lower(row[c], after[c + 1]);
        if (c > 0) lower(row[c], after[c - 1]);
      }
    }
  }

  // The rings around (column, row) that hold no point: below the distance to the grid for a cell
  // outside it, and below the nearest filled cell's distance, less the way to the grid.
  int EmptyRings(int column, int row) const {
    const int c = std::clamp(column, 0, columns_ - 1), r = std::clamp(row, 0, rows_ - 1);
    const int outside = std::max(std::abs(column - c), std::abs(row - r));
    return std::max(outside, static_cast<int>(empty_rings_[r * columns_ + c]) - outside);
  }

  void Copy(pcl::Indices& indices, std::vector<float>& sq_distances) const {
    indices.resize(best_.size());
    sq_distances.resize(best_.size());
    for (std::size_t j = 0; j < best_.size(); ++j) {
      sq_distances[j] = best_[j].first;
      indices[j] = best_[j].second;
    }
  }

  const double cell_;
  mutable int max_rings_ = 0;  ///< mutable only so that radiusSearch can widen it for one call
  float origin_x_ = 0.0f, origin_y_ = 0.0f;
  int columns_ = 0, rows_ = 0;
  std::vector<int> cell_start_;
  std::vector<std::uint16_t> empty_rings_;  ///< per cell, see ComputeEmptyRings
  std::vector<Entry> points_;
  mutable std::vector<std::pair<float, int>> best_;
};

}  // namespace raslam::registration::internal
