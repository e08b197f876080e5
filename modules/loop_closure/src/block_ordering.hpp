#pragma once

// Private to loop_closure: a fill-reducing order of the poses for the sparse Cholesky factors.

#include <cstddef>
#include <utility>
#include <vector>

namespace raslam::loop_closure::internal {

/// Approximate minimum degree order of `count` unknown blocks tied by `pairs` (block indices, both
/// < count, either order, repeats allowed): result[block] = its position in the elimination order.
/// Ordering the poses rather than their scalar coordinates gives the same quality of order at a
/// ninth of the cost (a 3×3 block per pair instead of 9 scalar entries).
std::vector<int> MinimumDegreeOrder(std::size_t count, const std::vector<std::pair<int, int>>& pairs);

}  // namespace raslam::loop_closure::internal
