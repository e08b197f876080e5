#include "raslam/loop_closure/pose_graph.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include "block_ordering.hpp"

namespace raslam::loop_closure {
namespace {

constexpr std::size_t kFixed = std::numeric_limits<std::size_t>::max();
// A step that moves no coordinate by more than this (metres, radians) ends the iterations.
constexpr double kNegligibleStep = 1e-10;

// IRLS weight ρ'(s) of the kernel at s = eᵀ I e.
double RobustWeight(RobustKernel kernel, double width, double chi_square) {
  switch (kernel) {
    case RobustKernel::kNone:
      return 1.0;
    case RobustKernel::kHuber: {
      const double distance = std::sqrt(chi_square);
      return distance <= width ? 1.0 : width / distance;
    }
    case RobustKernel::kCauchy:
      return 1.0 / (1.0 + chi_square / (width * width));
  }
  return 1.0;
}

void Validate(const OptimizerOptions& options) {
  if (!(options.kernel_width > 0.0) || !std::isfinite(options.kernel_width))
    throw std::invalid_argument("OptimizerOptions.kernel_width must be > 0");
  if (options.max_iterations < 0) throw std::invalid_argument("OptimizerOptions.max_iterations must be >= 0");
  if (!(options.initial_lambda > 0.0) || !std::isfinite(options.initial_lambda))
    throw std::invalid_argument("OptimizerOptions.initial_lambda must be > 0");
  if (!(options.relative_chi_square_tolerance >= 0.0))
    throw std::invalid_argument("OptimizerOptions.relative_chi_square_tolerance must be >= 0");
}

using SparseMatrix = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;

// The normal equations H δ = -b over the free poses, 3 unknowns each. The sparsity pattern is
// built once (3x3 blocks, both triangles); each edge keeps where its four blocks live in the value
// array, so a linearisation only overwrites numbers.
class NormalEquations {
 public:
  explicit NormalEquations(const PoseGraph& graph) : variable_(graph.size(), kFixed) {
    std::size_t count = 0;
    for (std::size_t v = 0; v < graph.size(); ++v)
      if (v != graph.fixed_vertex) variable_[v] = count++;
    const int n = static_cast<int>(3 * count);
    // Number the unknowns in a fill-reducing order of the poses, so the factorisation needs none.
    std::vector<std::pair<int, int>> pairs;
    pairs.reserve(graph.edges.size());
    for (const PoseEdge& edge : graph.edges) {
      const std::size_t a = variable_[edge.from], b = variable_[edge.to];
      if (a != kFixed && b != kFixed) pairs.emplace_back(static_cast<int>(a), static_cast<int>(b));
    }
    const std::vector<int> position = internal::MinimumDegreeOrder(count, pairs);
    for (std::size_t& v : variable_)
      if (v != kFixed) v = static_cast<std::size_t>(position[v]);

    // Block rows of each block column, sorted and unique.
    std::vector<std::vector<std::size_t>> rows(count);
    for (std::size_t v = 0; v < count; ++v) rows[v].push_back(v);
    for (const PoseEdge& edge : graph.edges) {
      const std::size_t a = variable_[edge.from], b = variable_[edge.to];
      if (a != kFixed && b != kFixed) {
        rows[a].push_back(b);
        rows[b].push_back(a);
      }
    }
    std::vector<int> column_start(count + 1, 0);  // first value of block column c, per scalar column
    for (std::size_t c = 0; c < count; ++c) {
      std::sort(rows[c].begin(), rows[c].end());
      rows[c].erase(std::unique(rows[c].begin(), rows[c].end()), rows[c].end());
      column_start[c + 1] = column_start[c] + static_cast<int>(9 * rows[c].size());
    }
    hessian_.resize(n, n);
    hessian_.resizeNonZeros(column_start[count]);
    int* outer = hessian_.outerIndexPtr();
    int* inner = hessian_.innerIndexPtr();
    for (std::size_t c = 0; c < count; ++c) {
      const int block_rows = static_cast<int>(rows[c].size());
      for (int k = 0; k < 3; ++k) {
        const int start = column_start[c] + k * 3 * block_rows;
        outer[3 * c + k] = start;
        for (int r = 0; r < block_rows; ++r)
          for (int i = 0; i < 3; ++i) inner[start + 3 * r + i] = static_cast<int>(3 * rows[c][r]) + i;
      }
    }
    outer[n] = column_start[count];

    // Offset of block (row r, column c): the value of its entry (i, k) is at offset + k*3*|rows[c]| + i.
    auto block = [&](std::size_t r, std::size_t c) {
      const auto it = std::lower_bound(rows[c].begin(), rows[c].end(), r);
      return Block{column_start[c] + static_cast<int>(3 * (it - rows[c].begin())),
                   static_cast<int>(3 * rows[c].size())};
    };
    diagonal_.reserve(count);
    for (std::size_t v = 0; v < count; ++v) diagonal_.push_back(block(v, v));
    edge_blocks_.reserve(graph.edges.size());
    for (const PoseEdge& edge : graph.edges) {
      const std::size_t a = variable_[edge.from], b = variable_[edge.to];
      EdgeBlocks blocks;
      if (a != kFixed) blocks.aa = block(a, a);
      if (b != kFixed) blocks.bb = block(b, b);
      if (a != kFixed && b != kFixed) {
        blocks.ab = block(a, b);
        blocks.ba = block(b, a);
      }
      edge_blocks_.push_back(blocks);
    }
    gradient_.resize(n);
  }

  std::size_t variable(std::size_t vertex) const { return variable_[vertex]; }
  int unknowns() const { return static_cast<int>(hessian_.rows()); }

  /// Fills H = Σ wJᵀIJ and b = Σ wJᵀIe at the graph's poses; returns Σ ρ(eᵀ I e).
  double Linearize(const PoseGraph& graph, const OptimizerOptions& options) {
    std::fill_n(hessian_.valuePtr(), hessian_.nonZeros(), 0.0);
    undamped_diagonal_.clear();
    damping_.setZero(3 * static_cast<Eigen::Index>(diagonal_.size()));
    gradient_.setZero();
    double cost = 0.0;
    for (std::size_t k = 0; k < graph.edges.size(); ++k) {
      const PoseEdge& edge = graph.edges[k];
      const Pose2& xi = graph.poses[edge.from];
      const Pose2& xj = graph.poses[edge.to];
      const Eigen::Vector3d e = EdgeError(xi, xj, edge.measurement);
      const double chi_square = e.dot(edge.information * e);
      cost += RobustCost(options.kernel, options.kernel_width, chi_square);
      const double w = RobustWeight(options.kernel, options.kernel_width, chi_square);
      Eigen::Matrix3d a, b;
      EdgeJacobians(xi, xj, edge.measurement, &a, &b);
      const Eigen::Matrix3d weighted = w * edge.information;
      const Eigen::Matrix3d at_i = a.transpose() * weighted;
      const Eigen::Matrix3d bt_i = b.transpose() * weighted;
      const EdgeBlocks& blocks = edge_blocks_[k];
      const std::size_t vi = variable_[edge.from], vj = variable_[edge.to];
      if (vi != kFixed) {
        Add(blocks.aa, at_i * a);
        gradient_.segment<3>(3 * vi) += at_i * e;
      }
      if (vj != kFixed) {
        Add(blocks.bb, bt_i * b);
        gradient_.segment<3>(3 * vj) += bt_i * e;
      }
      if (vi != kFixed && vj != kFixed) {
        const Eigen::Matrix3d ab = at_i * b;
        Add(blocks.ab, ab);
        Add(blocks.ba, ab.transpose());
      }
    }
    return cost;
  }

  /// Damps H: adds λ·dᵢ to every diagonal entry, dᵢ the entry's undamped value (Marquardt's
  /// scaling: invariant to the units of each pose coordinate), floored at 1e-12 of the largest.
  /// Damp(0) restores the undamped H.
  void Damp(double lambda) {
    double* values = hessian_.valuePtr();
    if (undamped_diagonal_.empty()) {
      undamped_diagonal_.reserve(3 * diagonal_.size());
      double largest = 0.0;
      for (const Block& d : diagonal_)
        for (int i = 0; i < 3; ++i) {
          undamped_diagonal_.push_back(values[d.offset + i * d.stride + i]);
          largest = std::max(largest, undamped_diagonal_.back());
        }
      for (double& value : undamped_diagonal_) value = std::max(value, 1e-12 * largest);
    }
    damping_.resize(undamped_diagonal_.size());
    std::size_t k = 0;
    for (const Block& d : diagonal_)
      for (int i = 0; i < 3; ++i, ++k) {
        double& value = values[d.offset + i * d.stride + i];
        value -= damping_[k];
        damping_[k] = lambda * undamped_diagonal_[k];
        value += damping_[k];
      }
  }
  /// The damping added to the diagonal by the last Damp, one entry per unknown.
  const Eigen::VectorXd& damping() const { return damping_; }

  /// Solves H δ = -b; false when H is not positive definite.
  bool Solve(Eigen::VectorXd* step) {
    if (!analyzed_) {
      solver_.analyzePattern(hessian_);
      analyzed_ = true;
    }
    solver_.factorize(hessian_);
    if (solver_.info() != Eigen::Success) return false;
    *step = solver_.solve(-gradient_);
    return solver_.info() == Eigen::Success && step->allFinite();
  }
  const Eigen::VectorXd& gradient() const { return gradient_; }

 private:
  struct Block {
    int offset = -1;  // value index of the block's (0, 0) entry
    int stride = 0;   // values between the block's columns
  };
  struct EdgeBlocks {
    Block aa, bb, ab, ba;  // (from, from), (to, to), (from, to), (to, from)
  };
  void Add(const Block& block, const Eigen::Matrix3d& m) {
    double* values = hessian_.valuePtr() + block.offset;
    for (int k = 0; k < 3; ++k)
      for (int i = 0; i < 3; ++i) values[k * block.stride + i] += m(i, k);
  }

  std::vector<std::size_t> variable_;  // vertex -> variable index, kFixed for the fixed vertex
  SparseMatrix hessian_;
  Eigen::VectorXd gradient_;
  std::vector<Block> diagonal_;
  std::vector<double> undamped_diagonal_;  // empty until the first Damp after a Linearize
  Eigen::VectorXd damping_;
  std::vector<EdgeBlocks> edge_blocks_;
  Eigen::SimplicialLDLT<SparseMatrix, Eigen::Lower, Eigen::NaturalOrdering<int>> solver_;
  bool analyzed_ = false;
};

// Applies x ⊞ δ to every free pose (additive coordinates, angle wrapped).
void ApplyStep(const NormalEquations& equations, const Eigen::VectorXd& step, PoseGraph* graph) {
  for (std::size_t v = 0; v < graph->size(); ++v) {
    const std::size_t i = equations.variable(v);
    if (i == kFixed) continue;
    graph->poses[v] = Pose2::FromVector(graph->poses[v].vector() + step.segment<3>(3 * i));
  }
}

// What the iterations carry from one to the next.
struct IterationState {
  double cost = 0.0;     ///< robust χ² at the linearisation point
  double lambda = 0.0;   ///< Levenberg-Marquardt damping
  double nu = 2.0;       ///< λ's growth factor on the next failure
  Eigen::VectorXd step;  ///< the last solution of the normal equations
};

enum class Outcome { kGoOn, kConverged, kSolverFailed };

// Grows λ by ν, and ν by 2; false when λ has left its range (beyond 1e16, or not finite).
bool DampHarder(IterationState* state) {
  state->lambda *= state->nu;
  state->nu *= 2.0;
  return std::isfinite(state->lambda) && !(state->lambda > 1e16);
}

// After a Levenberg-Marquardt step that did not lower the cost (and was undone): damps harder.
// Converged when λ leaves its range (no step lowers the cost: a minimum) or when the step
// would have changed the cost by less than the tolerance.
Outcome RejectStep(const OptimizerOptions& options, double new_cost, double predicted, IterationState* state) {
  if (!DampHarder(state)) return Outcome::kConverged;
  if (std::abs(state->cost - new_cost) <= options.relative_chi_square_tolerance * state->cost &&
      predicted <= options.relative_chi_square_tolerance * state->cost) {
    return Outcome::kConverged;
  }
  return Outcome::kGoOn;
}

// One iteration from the linearisation at the graph's poses: solves for a step and applies it,
// then relinearises. Levenberg-Marquardt damps the system first, and undoes a step that does not
// lower the cost.
Outcome Iterate(NormalEquations& equations, const OptimizerOptions& options, PoseGraph& graph, IterationState* state) {
  const bool lm = options.algorithm == Algorithm::kLevenbergMarquardt;
  if (lm) equations.Damp(state->lambda);
  if (!equations.Solve(&state->step)) {
    // Not positive definite even when damped: damp harder.
    if (!lm || !DampHarder(state)) return Outcome::kSolverFailed;
    return Outcome::kGoOn;
  }
  const Eigen::VectorXd& step = state->step;
  // A step below round-off of the coordinates: at the minimum (χ² near 0 when the measurements
  // agree exactly, where the relative fall is all noise).
  const bool negligible_step = step.lpNorm<Eigen::Infinity>() <= kNegligibleStep;
  const std::vector<Pose2> previous = graph.poses;
  ApplyStep(equations, step, &graph);
  const double new_cost = RobustChiSquare(graph, options.kernel, options.kernel_width);
  const double cost = state->cost;
  if (lm) {
    // Gain ratio: actual fall over the fall the damped quadratic model predicts, δᵀ(Dδ − b)
    // with D the damping (the model of Σ eᵀIe is χ² + 2bᵀδ + δᵀHδ, and (H + D)δ = −b).
    const double predicted = step.dot(equations.damping().cwiseProduct(step) - equations.gradient());
    const double rho = predicted > 0.0 ? (cost - new_cost) / predicted : -1.0;
    if (negligible_step && std::isfinite(new_cost) && new_cost <= cost * (1.0 + 1e-12)) {
      return Outcome::kConverged;
    }
    if (rho <= 0.0 || !std::isfinite(new_cost)) {
      graph.poses = previous;
      return RejectStep(options, new_cost, predicted, state);
    }
    // Nielsen's update (Madsen, Nielsen & Tingleff 2004, "Methods for non-linear least squares
    // problems", Sec. 3.2): shrink λ by up to 3 after a good step, grow it by ν, 2ν, ... on failures.
    state->lambda *= std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * rho - 1.0, 3));
    state->nu = 2.0;
  }
  const double fall = cost - new_cost;
  state->cost = equations.Linearize(graph, options);
  if (negligible_step || std::abs(fall) <= options.relative_chi_square_tolerance * std::max(state->cost + fall, 0.0)) {
    return Outcome::kConverged;
  }
  return Outcome::kGoOn;
}

// Iterates until convergence, a solver failure or max_iterations; sets those fields of `result`.
// The graph has two vertices or more, an edge or more and a valid fixed vertex.
void RunIterations(PoseGraph& graph, const OptimizerOptions& options, OptimizationResult* result) {
  NormalEquations equations(graph);
  IterationState state;
  state.cost = equations.Linearize(graph, options);
  state.lambda = options.initial_lambda;
  while (result->iterations < options.max_iterations) {
    if (state.cost <= 0.0) {
      result->converged = true;
      return;
    }
    ++result->iterations;
    const Outcome outcome = Iterate(equations, options, graph, &state);
    if (outcome == Outcome::kConverged) {
      result->converged = true;
      return;
    }
    if (outcome == Outcome::kSolverFailed) {
      result->solver_failed = true;
      return;
    }
  }
}

}  // namespace

std::size_t PoseGraph::AddVertex(long id, const Pose2& pose) {
  ids.push_back(id);
  poses.push_back(pose);
  return poses.size() - 1;
}

void PoseGraph::AddEdge(std::size_t from, std::size_t to, const Pose2& measurement,
                        const Eigen::Matrix3d& information) {
  if (from >= size() || to >= size()) throw std::invalid_argument("PoseGraph::AddEdge: vertex index out of range");
  if (from == to) throw std::invalid_argument("PoseGraph::AddEdge: an edge needs two different vertices");
  PoseEdge edge;
  edge.from = from;
  edge.to = to;
  edge.measurement = measurement;
  edge.information = information;
  edges.push_back(edge);
}

Eigen::Vector3d EdgeError(const Pose2& map_from_i, const Pose2& map_from_j, const Pose2& measurement) {
  // Z⁻¹ (Xᵢ⁻¹ Xⱼ): translation R_zᵀ (R_iᵀ (t_j − t_i) − t_z), rotation θ_j − θ_i − θ_z.
  const Eigen::Vector2d i_from_j =
      map_from_i.rotation().transpose() * (map_from_j.translation() - map_from_i.translation());
  const Eigen::Vector2d t = measurement.rotation().transpose() * (i_from_j - measurement.translation());
  return {t.x(), t.y(), NormalizeAngle(map_from_j.theta() - map_from_i.theta() - measurement.theta())};
}

void EdgeJacobians(const Pose2& map_from_i, const Pose2& map_from_j, const Pose2& measurement, Eigen::Matrix3d* d_xi,
                   Eigen::Matrix3d* d_xj) {
  const double c = std::cos(map_from_i.theta()), s = std::sin(map_from_i.theta());
  const Eigen::Matrix2d rz_t = measurement.rotation().transpose();
  Eigen::Matrix2d ri_t;
  ri_t << c, s, -s, c;
  Eigen::Matrix2d dri_t;  // d(R_iᵀ)/dθ_i
  dri_t << -s, c, -c, -s;
  const Eigen::Vector2d delta = map_from_j.translation() - map_from_i.translation();
  const Eigen::Matrix2d rotation = rz_t * ri_t;
  d_xi->setZero();
  d_xi->topLeftCorner<2, 2>() = -rotation;
  d_xi->block<2, 1>(0, 2) = rz_t * dri_t * delta;
  (*d_xi)(2, 2) = -1.0;
  d_xj->setZero();
  d_xj->topLeftCorner<2, 2>() = rotation;
  (*d_xj)(2, 2) = 1.0;
}

Eigen::Vector3d EdgeError(const PoseGraph& graph, const PoseEdge& edge) {
  return EdgeError(graph.poses[edge.from], graph.poses[edge.to], edge.measurement);
}

double EdgeChiSquare(const PoseGraph& graph, const PoseEdge& edge) {
  const Eigen::Vector3d e = EdgeError(graph, edge);
  return e.dot(edge.information * e);
}

double ChiSquare(const PoseGraph& graph) {
  double sum = 0.0;
  for (const PoseEdge& edge : graph.edges) sum += EdgeChiSquare(graph, edge);
  return sum;
}

double RobustCost(RobustKernel kernel, double kernel_width, double chi_square) {
  switch (kernel) {
    case RobustKernel::kNone:
      return chi_square;
    case RobustKernel::kHuber: {
      const double distance = std::sqrt(chi_square);
      return distance <= kernel_width ? chi_square : 2.0 * kernel_width * distance - kernel_width * kernel_width;
    }
    case RobustKernel::kCauchy: {
      const double k2 = kernel_width * kernel_width;
      return k2 * std::log1p(chi_square / k2);
    }
  }
  return chi_square;
}

double RobustChiSquare(const PoseGraph& graph, RobustKernel kernel, double kernel_width) {
  double sum = 0.0;
  for (const PoseEdge& edge : graph.edges) sum += RobustCost(kernel, kernel_width, EdgeChiSquare(graph, edge));
  return sum;
}

OptimizationResult Optimize(PoseGraph& graph, const OptimizerOptions& options) {
  Validate(options);
  const auto start = std::chrono::steady_clock::now();
  OptimizationResult result;
  result.initial_chi_square = ChiSquare(graph);
  result.initial_robust_chi_square = RobustChiSquare(graph, options.kernel, options.kernel_width);
  if (graph.size() < 2 || graph.edges.empty()) {
    result.converged = true;
  } else {
    if (graph.fixed_vertex >= graph.size()) throw std::invalid_argument("PoseGraph.fixed_vertex is not a vertex index");
    RunIterations(graph, options, &result);
  }
  result.final_chi_square = ChiSquare(graph);
  result.final_robust_chi_square = RobustChiSquare(graph, options.kernel, options.kernel_width);
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace raslam::loop_closure
