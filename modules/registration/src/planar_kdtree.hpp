#pragma once

#include <memory>
#include <vector>

#include <flann/algorithms/dist.h>
#include <flann/algorithms/kdtree_single_index.h>
#include <flann/util/result_set.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>

namespace raslam::registration::internal {

/// A pcl::search::KdTree for planar clouds that answers each query on the calling thread.
///
/// PCL's KdTreeFLANN sends every single-point query through flann::NNIndex::knnSearch, which
/// opens an OpenMP parallel region per call; for ICP on 2D scans (a few hundred queries per
/// iteration) that overhead dominated the run time, mostly in futex calls. This class keeps the
/// same interface, so PCL's ICP and correspondence estimation use it unchanged, but builds a FLANN
/// single-index kd-tree over (x, y) and calls findNeighbors directly. z is ignored.
class PlanarKdTree : public pcl::search::KdTree<pcl::PointXYZ> {
 public:
  using Ptr = std::shared_ptr<PlanarKdTree>;
  using Index = flann::KDTreeSingleIndex<flann::L2_Simple<float>>;

  PlanarKdTree() : pcl::search::KdTree<pcl::PointXYZ>(/*sorted=*/true) {}

  void setInputCloud(const PointCloudConstPtr& cloud,
                     const pcl::IndicesConstPtr& indices = pcl::IndicesConstPtr()) override {
    input_ = cloud;
    indices_ = indices;
    coordinates_.clear();
    index_of_row_.clear();
    const auto add = [&](int i) {
      coordinates_.push_back((*cloud)[i].x);
      coordinates_.push_back((*cloud)[i].y);
      index_of_row_.push_back(i);
    };
    if (indices) {
      for (const auto i : *indices) add(i);
    } else {
      for (int i = 0; i < static_cast<int>(cloud->size()); ++i) add(i);
    }
    index_.reset();
    if (index_of_row_.empty()) return;
    flann::Matrix<float> data(coordinates_.data(), index_of_row_.size(), 2);
    index_ = std::make_unique<Index>(data, flann::KDTreeSingleIndexParams(/*leaf_max_size=*/8));
    index_->buildIndex();
  }

  int nearestKSearch(const pcl::PointXYZ& point, int k, pcl::Indices& k_indices,
                     std::vector<float>& k_sqr_distances) const override {
    k_indices.clear();
    k_sqr_distances.clear();
    if (!index_ || k <= 0) return 0;
    const std::size_t capacity = std::min<std::size_t>(static_cast<std::size_t>(k), index_of_row_.size());
    flann::KNNSimpleResultSet<float> result(capacity);
    const float query[2] = {point.x, point.y};
    index_->findNeighbors(result, query, search_params_);
    rows_.resize(capacity);
    distances_.resize(capacity);
    result.copy(rows_.data(), distances_.data(), capacity, /*sorted=*/true);
    k_indices.resize(capacity);
    k_sqr_distances.resize(capacity);
    for (std::size_t j = 0; j < capacity; ++j) {
      k_indices[j] = index_of_row_[rows_[j]];
      k_sqr_distances[j] = distances_[j];
    }
    return static_cast<int>(capacity);
  }

  int radiusSearch(const pcl::PointXYZ& point, double radius, pcl::Indices& k_indices,
                   std::vector<float>& k_sqr_distances, unsigned int max_nn = 0) const override {
    k_indices.clear();
    k_sqr_distances.clear();
    if (!index_) return 0;
    flann::RadiusResultSet<float> result(static_cast<float>(radius * radius));
    const float query[2] = {point.x, point.y};
    index_->findNeighbors(result, query, search_params_);
    const std::size_t found = result.size();
    rows_.resize(found);
    distances_.resize(found);
    result.copy(rows_.data(), distances_.data(), found, /*sorted=*/true);
    const std::size_t kept = max_nn > 0 ? std::min<std::size_t>(found, max_nn) : found;
    for (std::size_t j = 0; j < kept; ++j) {
      k_indices.push_back(index_of_row_[rows_[j]]);
      k_sqr_distances.push_back(distances_[j]);
    }
    return static_cast<int>(kept);
  }

 private:
  std::vector<float> coordinates_;  ///< x, y per row, owned: the FLANN index points into it
  std::vector<int> index_of_row_;   ///< cloud index of each row
  std::unique_ptr<Index> index_;
  flann::SearchParams search_params_{-1, 0.0f, true};
  mutable std::vector<std::size_t> rows_;  ///< scratch of the last query (not thread-safe)
  mutable std::vector<float> distances_;
};

}  // namespace raslam::registration::internal
