#include "raslam/loop_closure/initialization.hpp"

#include <cmath>
#include <deque>
#include <limits>
#include <stdexcept>
#include <vector>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include "block_ordering.hpp"

namespace raslam::loop_closure {
namespace {

constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();

// For each vertex, the index of the edge that reaches it from its tree parent (kNone for the
// fixed vertex), and the order in which vertices were reached (parents before children).
struct Tree {
  std::vector<std::size_t> parent_edge;
  std::vector<std::size_t> order;
};

std::vector<std::vector<std::size_t>> Incidence(const PoseGraph& graph) {
  std::vector<std::vector<std::size_t>> incident(graph.size());
  for (std::size_t k = 0; k < graph.edges.size(); ++k) {
    incident[graph.edges[k].from].push_back(k);
    incident[graph.edges[k].to].push_back(k);
  }
  return incident;
}

std::size_t Other(const PoseEdge& edge, std::size_t vertex) { return edge.from == vertex ? edge.to : edge.from; }

void CheckGraph(const PoseGraph& graph) {
  if (graph.fixed_vertex >= graph.size() && graph.size() > 0)
    throw std::invalid_argument("PoseGraph.fixed_vertex is not a vertex index");
}

// Breadth-first search over the edges from the vertices already in `tree.order`.
void GrowBreadthFirst(const PoseGraph& graph, Tree* tree) {
  const auto incident = Incidence(graph);
  std::vector<bool> reached(graph.size(), false);
  for (std::size_t v : tree->order) reached[v] = true;
  std::deque<std::size_t> queue(tree->order.begin(), tree->order.end());
  while (!queue.empty()) {
    const std::size_t v = queue.front();
    queue.pop_front();
    for (std::size_t k : incident[v]) {
      const std::size_t w = Other(graph.edges[k], v);
      if (reached[w]) continue;
      reached[w] = true;
      tree->parent_edge[w] = k;
      tree->order.push_back(w);
      queue.push_back(w);
    }
  }
  if (tree->order.size() != graph.size()) {
    for (std::size_t v = 0; v < graph.size(); ++v)
      if (!reached[v])
        throw std::invalid_argument("pose graph is not connected: vertex id " + std::to_string(graph.ids[v]) +
                                    " is not tied to the fixed vertex by any path of edges");
  }
}

Tree BreadthFirstTree(const PoseGraph& graph) {
  Tree tree{std::vector<std::size_t>(graph.size(), kNone), {graph.fixed_vertex}};
  GrowBreadthFirst(graph, &tree);
  return tree;
}

// map_from_child from map_from_parent and the edge between them.
Pose2 Across(const PoseEdge& edge, std::size_t parent, const Pose2& map_from_parent) {
  return edge.from == parent ? map_from_parent * edge.measurement : map_from_parent * edge.measurement.inverse();
}

void ComposeAlong(const Tree& tree, PoseGraph& graph) {
  for (std::size_t v : tree.order) {
    const std::size_t k = tree.parent_edge[v];
    if (k == kNone) continue;
    const PoseEdge& edge = graph.edges[k];
    const std::size_t parent = Other(edge, v);
    graph.poses[v] = Across(edge, parent, graph.poses[parent]);
  }
}

using SparseMatrix = Eigen::SparseMatrix<double>;
using Triplets = std::vector<Eigen::Triplet<double>>;

Eigen::VectorXd SolveSymmetric(int n, const Triplets& triplets, const Eigen::VectorXd& rhs, const char* what) {
  SparseMatrix h(n, n);
  h.setFromTriplets(triplets.begin(), triplets.end());
  Eigen::SimplicialLDLT<SparseMatrix, Eigen::Lower, Eigen::NaturalOrdering<int>> solver(h);
  if (solver.info() != Eigen::Success)
    throw std::invalid_argument(std::string("LAGO initialisation: the ") + what + " system is singular");
  return solver.solve(rhs);
}

// Unwrapped orientations along the tree, from the fixed vertex's.
std::vector<double> TreeOrientations(const PoseGraph& graph, const Tree& tree) {
  std::vector<double> tree_theta(graph.size(), 0.0);
  tree_theta[graph.fixed_vertex] = graph.poses[graph.fixed_vertex].theta();
  for (std::size_t v : tree.order) {
    const std::size_t k = tree.parent_edge[v];
    if (k == kNone) continue;
    const PoseEdge& edge = graph.edges[k];
    const std::size_t parent = Other(edge, v);
    tree_theta[v] = tree_theta[parent] + (edge.from == parent ? 1.0 : -1.0) * edge.measurement.theta();
  }
  return tree_theta;
}

// The unknown of each vertex (-1 for the fixed one), numbered in a fill-reducing order of the
// poses (both systems have the graph's pattern); `count` receives the number of unknowns.
std::vector<int> NumberUnknowns(const PoseGraph& graph, int* count) {
  std::vector<int> variable(graph.size(), -1);
  *count = 0;
  for (std::size_t v = 0; v < graph.size(); ++v)
    if (v != graph.fixed_vertex) variable[v] = (*count)++;
  std::vector<std::pair<int, int>> pairs;
  for (const PoseEdge& edge : graph.edges)
    if (variable[edge.from] >= 0 && variable[edge.to] >= 0) pairs.emplace_back(variable[edge.from], variable[edge.to]);
  const std::vector<int> position = internal::MinimumDegreeOrder(static_cast<std::size_t>(*count), pairs);
  for (int& i : variable)
    if (i >= 0) i = position[i];
  return variable;
}

// 1. Orientations: minimise Σ w (θⱼ − θᵢ − δᵢⱼ)², δᵢⱼ = θ_z + 2πk unwrapped against the tree.
// Returns every vertex's orientation, the fixed vertex keeping its tree orientation.
std::vector<double> SolveOrientations(const PoseGraph& graph, const std::vector<double>& tree_theta,
                                      const std::vector<int>& variable, int count) {
  Triplets triplets;
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(count);
  for (const PoseEdge& edge : graph.edges) {
    const double z = edge.measurement.theta();
    const double turns = std::round((tree_theta[edge.to] - tree_theta[edge.from] - z) / (2.0 * M_PI));
    const double delta = z + 2.0 * M_PI * turns;
    const double covariance = edge.information.inverse()(2, 2);
    const double w = covariance > 0.0 && std::isfinite(covariance) ? 1.0 / covariance : edge.information(2, 2);
    const int i = variable[edge.from], j = variable[edge.to];
    // Residual θⱼ − θᵢ − δ with a fixed endpoint moved to the right-hand side.
    double known = -delta;
    if (i < 0) known -= tree_theta[edge.from];
    if (j < 0) known += tree_theta[edge.to];
    if (i >= 0) {
      triplets.emplace_back(i, i, w);
      rhs[i] += w * known;
    }
    if (j >= 0) {
      triplets.emplace_back(j, j, w);
      rhs[j] -= w * known;
    }
    if (i >= 0 && j >= 0) {
      triplets.emplace_back(i, j, -w);
      triplets.emplace_back(j, i, -w);
    }
  }
  const Eigen::VectorXd theta = SolveSymmetric(count, triplets, rhs, "orientation");
  std::vector<double> orientation(graph.size(), tree_theta[graph.fixed_vertex]);
  for (std::size_t v = 0; v < graph.size(); ++v)
    if (variable[v] >= 0) orientation[v] = theta[variable[v]];
  return orientation;
}

// The 2 x 2 block of unknowns (r, c) of the position system.
void AddBlock(int r, int c, const Eigen::Matrix2d& block, Triplets* triplets) {
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b) triplets->emplace_back(2 * r + a, 2 * c + b, block(a, b));
}

// 2. Positions: minimise Σ dᵀ M d, d = tⱼ − tᵢ − Rᵢ t_z, M = Rᵢ R_z I_tt R_zᵀ Rᵢᵀ, with the
// orientations fixed. Sets every pose but the fixed one.
void SolvePositions(const std::vector<double>& orientation, const std::vector<int>& variable, int count,
                    PoseGraph& graph) {
  Triplets triplets;
  Eigen::VectorXd position_rhs = Eigen::VectorXd::Zero(2 * count);
  const Eigen::Vector2d fixed_position = graph.poses[graph.fixed_vertex].translation();
  for (const PoseEdge& edge : graph.edges) {
    const Eigen::Matrix2d ri = Eigen::Rotation2Dd(orientation[edge.from]).toRotationMatrix();
    const Eigen::Matrix2d rotation = ri * edge.measurement.rotation();
    const Eigen::Matrix2d m = rotation * edge.information.topLeftCorner<2, 2>() * rotation.transpose();
    const int i = variable[edge.from], j = variable[edge.to];
    Eigen::Vector2d known = -ri * edge.measurement.translation();
    if (i < 0) known -= fixed_position;
    if (j < 0) known += fixed_position;
    if (i >= 0) {
      AddBlock(i, i, m, &triplets);
      position_rhs.segment<2>(2 * i) += m * known;
    }
    if (j >= 0) {
      AddBlock(j, j, m, &triplets);
      position_rhs.segment<2>(2 * j) -= m * known;
    }
    if (i >= 0 && j >= 0) {
      AddBlock(i, j, -m, &triplets);
      AddBlock(j, i, -m, &triplets);
    }
  }
  const Eigen::VectorXd positions = SolveSymmetric(2 * count, triplets, position_rhs, "position");
  for (std::size_t v = 0; v < graph.size(); ++v) {
    if (variable[v] < 0) continue;
    const int i = variable[v];
    graph.poses[v] = Pose2(positions[2 * i], positions[2 * i + 1], orientation[v]);
  }
}

}  // namespace

void InitializeChain(PoseGraph& graph) {
  CheckGraph(graph);
  if (graph.size() == 0) return;
  // The edge between index k and k+1, per k.
  std::vector<std::size_t> sequential(graph.size(), kNone);
  for (std::size_t k = 0; k < graph.edges.size(); ++k) {
    const PoseEdge& edge = graph.edges[k];
    const std::size_t low = std::min(edge.from, edge.to), high = std::max(edge.from, edge.to);
    if (high == low + 1 && sequential[low] == kNone) sequential[low] = k;
  }
  Tree tree{std::vector<std::size_t>(graph.size(), kNone), {graph.fixed_vertex}};
  for (std::size_t v = graph.fixed_vertex; v + 1 < graph.size() && sequential[v] != kNone; ++v) {
    tree.parent_edge[v + 1] = sequential[v];
    tree.order.push_back(v + 1);
  }
  for (std::size_t v = graph.fixed_vertex; v > 0 && sequential[v - 1] != kNone; --v) {
    tree.parent_edge[v - 1] = sequential[v - 1];
    tree.order.push_back(v - 1);
  }
  GrowBreadthFirst(graph, &tree);
  ComposeAlong(tree, graph);
}

void InitializeSpanningTree(PoseGraph& graph) {
  CheckGraph(graph);
  if (graph.size() == 0) return;
  ComposeAlong(BreadthFirstTree(graph), graph);
}

void InitializeLago(PoseGraph& graph) {
  CheckGraph(graph);
  if (graph.size() < 2) return;
  const std::vector<double> tree_theta = TreeOrientations(graph, BreadthFirstTree(graph));
  int count = 0;
  const std::vector<int> variable = NumberUnknowns(graph, &count);
  const std::vector<double> orientation = SolveOrientations(graph, tree_theta, variable, count);
  SolvePositions(orientation, variable, count, graph);
}

void Initialize(PoseGraph& graph, Initialization initialization) {
  switch (initialization) {
    case Initialization::kFile:
      return;
    case Initialization::kChain:
      return InitializeChain(graph);
    case Initialization::kSpanningTree:
      return InitializeSpanningTree(graph);
    case Initialization::kLago:
      return InitializeLago(graph);
  }
}

std::string ToString(Initialization initialization) {
  switch (initialization) {
    case Initialization::kFile:
      return "file";
    case Initialization::kChain:
      return "chain";
    case Initialization::kSpanningTree:
      return "tree";
    case Initialization::kLago:
      return "lago";
  }
  return "?";
}

Initialization ParseInitialization(const std::string& name) {
  if (name == "file") return Initialization::kFile;
  if (name == "chain") return Initialization::kChain;
  if (name == "tree") return Initialization::kSpanningTree;
  if (name == "lago") return Initialization::kLago;
  throw std::invalid_argument("unknown initialisation '" + name + "' (file, chain, tree or lago)");
}

}  // namespace raslam::loop_closure
