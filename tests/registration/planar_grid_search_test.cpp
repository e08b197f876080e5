// The grid search behind the matcher must give exactly what brute force gives.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "../../modules/registration/src/planar_grid_search.hpp"

namespace raslam::registration::internal {
namespace {

using Cloud = pcl::PointCloud<pcl::PointXYZ>;

std::vector<std::pair<float, int>> BruteForce(const Cloud& cloud, const pcl::PointXYZ& q) {
  std::vector<std::pair<float, int>> all;
  for (int i = 0; i < static_cast<int>(cloud.size()); ++i) {
    const float dx = cloud[i].x - q.x, dy = cloud[i].y - q.y;
    all.emplace_back(dx * dx + dy * dy, i);
  }
  std::sort(all.begin(), all.end());
  return all;
}

class PlanarGridSearchTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> coordinate(-5.0f, 5.0f);
    cloud_ = std::make_shared<Cloud>();
    for (int i = 0; i < 500; ++i) cloud_->points.emplace_back(coordinate(rng), coordinate(rng), 0.0f);
    cloud_->width = 500;
    cloud_->height = 1;
    for (int i = 0; i < 200; ++i) queries_.emplace_back(1.2f * coordinate(rng), 1.2f * coordinate(rng), 0.0f);
  }
  Cloud::Ptr cloud_;
  std::vector<pcl::PointXYZ> queries_;
};

TEST_F(PlanarGridSearchTest, NearestNeighboursEqualBruteForceWithinTheRadius) {
  PlanarGridSearch search(0.2, 2.0);
  search.setInputCloud(cloud_);
  pcl::Indices indices;
  std::vector<float> sq_distances;
  for (const auto& q : queries_) {
    const auto expected = BruteForce(*cloud_, q);
    for (const int k : {1, 5}) {
      search.nearestKSearch(q, k, indices, sq_distances);
      ASSERT_FALSE(indices.empty());
      if (expected[k - 1].first > 4.0f) continue;  // beyond the search radius: not promised
      ASSERT_EQ(indices.size(), static_cast<std::size_t>(k));
      for (int j = 0; j < k; ++j) EXPECT_FLOAT_EQ(sq_distances[j], expected[j].first);
    }
  }
}

TEST_F(PlanarGridSearchTest, FarQueryGetsTheSentinelThatEveryGateRejects) {
  PlanarGridSearch search(0.2, 1.0);
  search.setInputCloud(cloud_);
  pcl::Indices indices;
  std::vector<float> sq_distances;
  search.nearestKSearch(pcl::PointXYZ(100.0f, 100.0f, 0.0f), 1, indices, sq_distances);
  ASSERT_EQ(indices.size(), 1u);
  EXPECT_TRUE(std::isinf(sq_distances[0]));
}

TEST_F(PlanarGridSearchTest, RadiusSearchEqualsBruteForce) {
  PlanarGridSearch search(0.2, 1.0);
  search.setInputCloud(cloud_);
  pcl::Indices indices;
  std::vector<float> sq_distances;
  for (const auto& q : queries_) {
    const auto expected = BruteForce(*cloud_, q);
    const auto inside = std::count_if(expected.begin(), expected.end(), [](const auto& e) { return e.first <= 0.49f; });
    search.radiusSearch(q, 0.7, indices, sq_distances);
    ASSERT_EQ(static_cast<long>(indices.size()), inside);
    for (std::size_t j = 0; j < indices.size(); ++j) EXPECT_FLOAT_EQ(sq_distances[j], expected[j].first);
  }
}

}  // namespace
}  // namespace raslam::registration::internal
