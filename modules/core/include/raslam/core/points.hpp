#pragma once

#include <vector>

#include <Eigen/Core>
#include <Eigen/StdVector>

namespace raslam {

/// Planar points (metres), in the frame their name gives.
using Points2f = std::vector<Eigen::Vector2f, Eigen::aligned_allocator<Eigen::Vector2f>>;

}  // namespace raslam
