#pragma once

// Initial guesses for a pose graph. The optimizer converges to the local minimum nearest its start,
// and the SE(2) cost is not convex in the orientations: the error's angle is wrapped to (-π, π],
// so a loop edge whose start rotation error is off by more than π from the one at the optimum is
// pulled towards the wrong 2π cycle. On MIT (Killian Court) the file's poses are the chained
// odometry, whose heading drifts from the optimum's by up to 6.2 rad (a full turn); 7 of its 20
// loop edges start with a rotation error more than π/2 away from the optimum's, and Gauss-Newton or
// Levenberg-Marquardt from there settle at χ² = 770.66 instead of 41.16. A breadth-first spanning
// tree (short paths through the loop edges, little drift) already starts in the right basin; LAGO's
// linear orientation estimate (Carlone et al., ICRA 2013) resolves each loop's 2π ambiguity against
// that tree and then spreads the loop error by least squares, the best start on all five reference
// graphs (bench/posegraphs), so it is the default of `raslam optimize`.

#include <string>

#include "raslam/loop_closure/pose_graph.hpp"

namespace raslam::loop_closure {

enum class Initialization {
  kFile,          ///< keep the poses as they are (read from the file)
  kChain,         ///< compose the sequential edges i → i+1 from the fixed vertex; a spanning tree for the rest
  kSpanningTree,  ///< compose the edges of a breadth-first spanning tree from the fixed vertex
  kLago,          ///< orientations by linear least squares, then positions by linear least squares
};

/// The poses from the sequential edges (between vertex indices k and k+1, either direction),
/// walking forward and backward from the fixed vertex, whose pose is kept; vertices the chain does
/// not reach are composed along a breadth-first spanning tree from the ones it does.
/// Throws std::invalid_argument when a vertex is not connected to the fixed vertex.
void InitializeChain(PoseGraph& graph);

/// The poses composed along a breadth-first spanning tree of the edges from the fixed vertex (its
/// pose is kept): every vertex is reached by the fewest edges, so the least drift accumulates.
/// Throws std::invalid_argument when a vertex is not connected to the fixed vertex.
void InitializeSpanningTree(PoseGraph& graph);

/// LAGO-style linear initialisation. 1. Orientations: along the breadth-first spanning tree the
/// measured rotations are summed without wrapping; every other edge's rotation is unwrapped by the
/// multiple of 2π that makes it agree with the tree (θⱼ − θᵢ = θ_z + 2πk); the orientations are then
/// the weighted linear least-squares solution of all those relative rotations (weight: the
/// rotation's marginal information 1/Σ_θθ). 2. Positions: with the orientations fixed, tⱼ − tᵢ =
/// Rᵢ t_z is linear in the positions; solved by weighted least squares (the edge's translation
/// information rotated into the map frame). The fixed vertex keeps its pose.
/// Throws std::invalid_argument when a vertex is not connected to the fixed vertex.
void InitializeLago(PoseGraph& graph);

/// Dispatches to one of the above (kFile changes nothing).
void Initialize(PoseGraph& graph, Initialization initialization);

/// "file", "chain", "tree", "lago".
std::string ToString(Initialization initialization);
/// Inverse of ToString; throws std::invalid_argument naming the accepted names.
Initialization ParseInitialization(const std::string& name);

}  // namespace raslam::loop_closure
