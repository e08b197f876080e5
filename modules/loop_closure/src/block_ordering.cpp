#include "block_ordering.hpp"

#include <Eigen/OrderingMethods>
#include <Eigen/SparseCore>

namespace raslam::loop_closure::internal {

std::vector<int> MinimumDegreeOrder(std::size_t count, const std::vector<std::pair<int, int>>& pairs) {
  const int n = static_cast<int>(count);
  std::vector<Eigen::Triplet<double>> entries;
  entries.reserve(2 * pairs.size() + count);
  for (int i = 0; i < n; ++i) entries.emplace_back(i, i, 1.0);
  for (const auto& [a, b] : pairs) {
    entries.emplace_back(a, b, 1.0);
    entries.emplace_back(b, a, 1.0);
  }
  Eigen::SparseMatrix<double, Eigen::ColMajor, int> pattern(n, n);
  pattern.setFromTriplets(entries.begin(), entries.end());
  // Eigen's orderings return P⁻¹: indices()[k] is the block eliminated k-th.
  Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> eliminated;
  Eigen::AMDOrdering<int>()(pattern, eliminated);
  std::vector<int> position(count);
  for (int k = 0; k < n; ++k) position[eliminated.indices()[k]] = k;
  return position;
}

}  // namespace raslam::loop_closure::internal
