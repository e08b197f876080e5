#pragma once

// The pose-graph back end (Lu & Milios 1997, globally consistent alignment): poses of SE(2) tied
// by relative-pose measurements, optimised by sparse nonlinear least squares.

#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/StdVector>

#include "raslam/core/pose2.hpp"

namespace raslam::loop_closure {

/// A relative-pose measurement (g2o's EDGE_SE2): pose `to` in the frame of pose `from`, with the
/// information matrix of its (dx, dy, dθ) error (m⁻², m⁻¹rad⁻¹, rad⁻²; symmetric positive
/// definite).
struct PoseEdge {
  std::size_t from = 0;  ///< vertex index
  std::size_t to = 0;    ///< vertex index
  Pose2 measurement;     ///< from_from_to
  Eigen::Matrix3d information = Eigen::Matrix3d::Identity();
  EIGEN_MAKE_ALIGNED_OPERATOR_NEW
};

/// Vertices are indexed 0..n-1 in the order they were added; `ids` keeps the file's ids.
struct PoseGraph {
  std::vector<long> ids;
  std::vector<Pose2> poses;  ///< map_from_vertex
  std::vector<PoseEdge, Eigen::aligned_allocator<PoseEdge>> edges;
  std::size_t fixed_vertex = 0;  ///< held fixed by the optimizer

  /// Appends a vertex and returns its index.
  std::size_t AddVertex(long id, const Pose2& pose);
  /// Appends an edge; throws std::invalid_argument when an index is not a vertex or from == to.
  void AddEdge(std::size_t from, std::size_t to, const Pose2& measurement, const Eigen::Matrix3d& information);
  std::size_t size() const { return poses.size(); }
};

/// e = t2v(Z⁻¹ (Xᵢ⁻¹ Xⱼ)), the standard g2o SE(2) error, its angle wrapped to (-π, π]; χ² of an
/// edge is eᵀ I e. Xᵢ is the pose of `edge.from`, Xⱼ that of `edge.to`, Z the measurement.
Eigen::Vector3d EdgeError(const PoseGraph& graph, const PoseEdge& edge);
double EdgeChiSquare(const PoseGraph& graph, const PoseEdge& edge);
double ChiSquare(const PoseGraph& graph);  ///< Σ over the edges, no robust kernel

/// The same error for explicit poses: e = t2v(Z⁻¹ (Xᵢ⁻¹ Xⱼ)).
Eigen::Vector3d EdgeError(const Pose2& map_from_i, const Pose2& map_from_j, const Pose2& measurement);

/// Analytic Jacobians of EdgeError(xi, xj, z) with respect to the coordinates (x, y, θ) of xi
/// (`d_xi`) and of xj (`d_xj`). The optimizer's update is additive in these coordinates
/// (x += δx, y += δy, θ = wrap(θ + δθ)), so these are the Jacobians it linearises with.
void EdgeJacobians(const Pose2& map_from_i, const Pose2& map_from_j, const Pose2& measurement, Eigen::Matrix3d* d_xi,
                   Eigen::Matrix3d* d_xj);

/// Robust kernels, applied to an edge's squared Mahalanobis distance s = eᵀ I e by iteratively
/// reweighted least squares. With width k: Huber ρ(s) = s for √s ≤ k, 2k√s − k² beyond (weight
/// k/√s); Cauchy ρ(s) = k² ln(1 + s/k²) (weight 1/(1 + s/k²)).
enum class RobustKernel { kNone, kHuber, kCauchy };
enum class Algorithm { kGaussNewton, kLevenbergMarquardt };

/// ρ(s) of a kernel of the given width (s itself for kNone).
double RobustCost(RobustKernel kernel, double kernel_width, double chi_square);
/// Σ over the edges of ρ(eᵀ I e): the cost the optimizer minimises (ChiSquare for kNone).
double RobustChiSquare(const PoseGraph& graph, RobustKernel kernel, double kernel_width);

/// Options of Optimize; invalid values make it throw std::invalid_argument naming the field.
struct OptimizerOptions {
  Algorithm algorithm = Algorithm::kLevenbergMarquardt;
  RobustKernel kernel = RobustKernel::kNone;
  /// The kernel's width in units of the edge's Mahalanobis distance √(eᵀ I e); > 0.
  double kernel_width = 1.0;
  /// Linear systems solved at most (>= 0); an LM step retried with a larger λ counts as one more.
  int max_iterations = 100;
  /// Stop when χ² falls by less than this fraction in an iteration (>= 0). With a kernel, the
  /// robust cost is the one tested.
  double relative_chi_square_tolerance = 1e-9;
  /// Levenberg-Marquardt's first damping λ, relative to the diagonal of the normal equations
  /// (λ·diag(H) is added); > 0. Small, so that the first steps are Gauss-Newton steps unless they
  /// fail (on the five reference graphs 1e-5 took up to 2.5x the iterations of 1e-8).
  double initial_lambda = 1e-8;
};

struct OptimizationResult {
  double initial_chi_square = 0.0;         ///< ChiSquare before, without the kernel
  double final_chi_square = 0.0;           ///< ChiSquare after, without the kernel
  double initial_robust_chi_square = 0.0;  ///< the minimised cost (RobustChiSquare) before
  double final_robust_chi_square = 0.0;    ///< and after
  int iterations = 0;                      ///< linear systems solved
  /// The cost stopped falling by more than the tolerance, or a step moved no coordinate by more
  /// than 1e-10 m or rad, or (LM) no damping up to λ = 1e16 found a step that lowers the cost (or
  /// there was nothing to optimise).
  /// False when max_iterations ran out or the linear system could not be solved.
  bool converged = false;
  /// The normal equations were not positive definite (a vertex not tied to the fixed one, or a
  /// degenerate information matrix); the poses are those of the last accepted step.
  bool solver_failed = false;
  double seconds = 0.0;  ///< wall time of Optimize
};

/// Sparse nonlinear least squares over the poses (all but fixed_vertex), analytic Jacobians,
/// Eigen sparse Cholesky; the poses are updated in place. Gauss-Newton takes every step;
/// Levenberg-Marquardt damps the normal equations with λ·diag(H) and keeps only steps that lower the
/// cost (Nielsen's λ update). The optimizer finds the local minimum nearest the start: from a
/// start whose orientations are far off (accumulated odometry drift beyond ±π/2 around a loop)
/// it can stall in a wrong minimum, so start from InitializeLago (initialization.hpp).
OptimizationResult Optimize(PoseGraph& graph, const OptimizerOptions& options = {});

}  // namespace raslam::loop_closure
