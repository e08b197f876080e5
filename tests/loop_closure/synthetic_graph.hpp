#pragma once

// A small, fully known pose graph for the loop_closure tests: a robot drives `laps` laps of a
// square (side `side_meters`, `poses_per_side` poses a side), with odometry edges i -> i+1 and a
// loop edge between the poses at the same place on consecutive laps.

#include <cmath>
#include <cstddef>
#include <random>
#include <vector>

#include "raslam/loop_closure/pose_graph.hpp"

namespace raslam::loop_closure::testing {

struct SyntheticGraph {
  PoseGraph graph;           ///< poses at the truth; edges as measured
  std::vector<Pose2> truth;  ///< map_from_vertex
};

struct SyntheticOptions {
  int laps = 3;
  int poses_per_side = 6;
  double side_meters = 5.0;
  double translation_stddev_meters = 0.0;  ///< noise on every measurement
  double rotation_stddev_radians = 0.0;
  unsigned seed = 7;
};

inline Eigen::Matrix3d InformationOf(double translation_stddev, double rotation_stddev) {
  const double t = std::max(translation_stddev, 1e-3), r = std::max(rotation_stddev, 1e-3);
  return Eigen::Vector3d(1.0 / (t * t), 1.0 / (t * t), 1.0 / (r * r)).asDiagonal();
}

inline SyntheticGraph MakeSquareLaps(const SyntheticOptions& options = {}) {
  SyntheticGraph out;
  const int per_lap = 4 * options.poses_per_side;
  const double step = options.side_meters / options.poses_per_side;
  Pose2 pose;
  for (int k = 0; k < options.laps * per_lap; ++k) {
    out.truth.push_back(pose);
    out.graph.AddVertex(10 + 2 * k, pose);  // ids that are not the indices
    const bool corner = (k + 1) % options.poses_per_side == 0;
    pose = pose * Pose2(step, 0.0, corner ? M_PI / 2 : 0.0);
  }
  std::mt19937 random(options.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const Eigen::Matrix3d information = InformationOf(options.translation_stddev_meters, options.rotation_stddev_radians);
  auto measure = [&](std::size_t i, std::size_t j) {
    const Pose2 exact = Between(out.truth[i], out.truth[j]);
    const Pose2 noisy(exact.x() + options.translation_stddev_meters * normal(random),
                      exact.y() + options.translation_stddev_meters * normal(random),
                      exact.theta() + options.rotation_stddev_radians * normal(random));
    out.graph.AddEdge(i, j, noisy, information);
  };
  for (std::size_t k = 0; k + 1 < out.truth.size(); ++k) measure(k, k + 1);
  for (std::size_t k = per_lap; k < out.truth.size(); ++k) measure(k - per_lap, k);
  return out;
}

/// Largest distance between a pose and its truth, metres.
inline double MaxPositionError(const PoseGraph& graph, const std::vector<Pose2>& truth) {
  double worst = 0.0;
  for (std::size_t v = 0; v < truth.size(); ++v)
    worst = std::max(worst, (graph.poses[v].translation() - truth[v].translation()).norm());
  return worst;
}

}  // namespace raslam::loop_closure::testing
