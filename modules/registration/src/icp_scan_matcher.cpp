#include "raslam/registration/icp_scan_matcher.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <vector>

#include <pcl/console/print.h>
#include <pcl/registration/icp.h>
#include <pcl/registration/transformation_estimation_2D.h>
#include <pcl/search/kdtree.h>
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "planar_grid_search.hpp"

#include "raslam/core/require.hpp"

namespace raslam::registration {
namespace {

using PointT = IcpScanMatcher::PointT;
using Cloud = IcpScanMatcher::Cloud;

// Exposes the iteration count, which PCL keeps protected.
class PlanarIcp : public pcl::IterativeClosestPoint<PointT, PointT, float> {
 public:
  int iterations() const { return nr_iterations_; }
};

// PCL's TransformationEstimation2D for ICP's correspondences, with the same arithmetic in the
// same order (float centroids summed point by point, demeaned 4 x n matrices, H = S Tᵀ, the
// angle from H), without its type-erased point iterators, which cost more than the arithmetic.
class DirectTransformationEstimation2D : public pcl::registration::TransformationEstimation2D<PointT, PointT, float> {
 public:
  void estimateRigidTransformation(const pcl::PointCloud<PointT>& source, const pcl::PointCloud<PointT>& target,
                                   const pcl::Correspondences& correspondences,
                                   Matrix4& transformation) const override {
    const int n = static_cast<int>(correspondences.size());
    Eigen::Matrix<float, 4, 1> source_centroid = Centroid(source, correspondences, true);
    Eigen::Matrix<float, 4, 1> target_centroid = Centroid(target, correspondences, false);
    source_centroid[2] = 0.0f;  // as PCL: z is ignored
    target_centroid[2] = 0.0f;
    Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic> source_demeaned =
        Eigen::Matrix<float, 4, Eigen::Dynamic>::Zero(4, n);
    Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic> target_demeaned =
        Eigen::Matrix<float, 4, Eigen::Dynamic>::Zero(4, n);
    for (int i = 0; i < n; ++i) {
      const PointT& p = source[correspondences[i].index_query];
      const PointT& q = target[correspondences[i].index_match];
      source_demeaned(0, i) = p.x - source_centroid[0];
      source_demeaned(1, i) = p.y - source_centroid[1];
      source_demeaned(2, i) = p.z - source_centroid[2];
      target_demeaned(0, i) = q.x - target_centroid[0];
      target_demeaned(1, i) = q.y - target_centroid[1];
      target_demeaned(2, i) = q.z - target_centroid[2];
    }
    getTransformationFromCorrelation(source_demeaned, source_centroid, target_demeaned, target_centroid,
                                     transformation);
  }

 private:
  // pcl::compute3DCentroid over the finite points the correspondences name.
  static Eigen::Matrix<float, 4, 1> Centroid(const pcl::PointCloud<PointT>& cloud,
                                             const pcl::Correspondences& correspondences, bool source) {
    Eigen::Matrix<float, 4, 1> sum{0, 0, 0, 0};
    unsigned int count = 0;
    for (const pcl::Correspondence& c : correspondences) {
      const PointT& p = cloud[source ? c.index_query : c.index_match];
      if (!pcl::isFinite(p)) continue;
      sum[0] += p.x;
      sum[1] += p.y;
      sum[2] += p.z;
      ++count;
    }
    Eigen::Matrix<float, 4, 1> centroid = Eigen::Matrix<float, 4, 1>::Zero();
    if (count > 0) {
      centroid = sum;
      centroid /= static_cast<float>(count);
      centroid[3] = 1;
    }
    return centroid;
  }
};

Eigen::Matrix4f ToMatrix4(const Pose2& pose) {
  Eigen::Matrix4f m = Eigen::Matrix4f::Identity();
  const float c = static_cast<float>(std::cos(pose.theta()));
  const float s = static_cast<float>(std::sin(pose.theta()));
  m(0, 0) = c;
  m(0, 1) = -s;
  m(1, 0) = s;
  m(1, 1) = c;
  m(0, 3) = static_cast<float>(pose.x());
  m(1, 3) = static_cast<float>(pose.y());
  return m;
}

Pose2 FromMatrix4(const Eigen::Matrix4f& m) {
  return {m(0, 3), m(1, 3), std::atan2(static_cast<double>(m(1, 0)), static_cast<double>(m(0, 0)))};
}

constexpr const char* kOptions = "IcpOptions";

// Cell of the nearest-neighbour grid over the target: near the typical correspondence distance.
constexpr double kGridCellMeters = 0.1;
/// IcpOptions::weak_axis_keeps_guess_anisotropy: a scan with more than this fraction of its
/// inliers at corners or trunks (no line through the target's neighbours) is not degenerate.
constexpr double kMaxOffLineFraction = 0.2;

// Normal state of a target point: computed lazily, at most once per target.
// kValid: on a line (the normal is known); kCorner: enough neighbours but no line (a corner, a
// trunk), a point that fixes both directions; kInvalid: too few neighbours to tell.
enum class NormalState : std::uint8_t { kUnknown, kValid, kCorner, kInvalid };

}  // namespace

class IcpScanMatcher::Impl {
 public:
  explicit Impl(const IcpOptions& options) : options_(options) {
    icp_.setTransformationEstimation(std::make_shared<DirectTransformationEstimation2D>());
    icp_.setMaximumIterations(options.max_iterations);
    icp_.setTransformationEpsilon(options.transformation_epsilon);
    icp_.setEuclideanFitnessEpsilon(0.0);
  }

  void SetTarget(const Cloud::ConstPtr& target) {
    target_ = target;
    tree_ = std::make_shared<internal::PlanarGridSearch>(
        kGridCellMeters,
        std::max({options_.coarse_correspondence_distance_meters, options_.max_correspondence_distance_meters,
                  options_.inlier_distance_meters, options_.normal_radius_meters}));
    tree_->setInputCloud(target_);
    icp_.setInputTarget(target_);
    icp_.setSearchMethodTarget(tree_, /*force_no_recompute=*/true);
    normals_.assign(target_->size(), Eigen::Vector2d::Zero());
    normal_state_.assign(target_->size(), NormalState::kUnknown);
  }

  MatchResult Match(const Cloud::ConstPtr& source, const Pose2& guess, bool coarse) {
    MatchResult result;
    result.target_from_source = guess;
    if (!target_ || target_->size() < options_.min_points) {
      result.failure = "target has too few points";
      return result;
    }
    if (source->size() < options_.min_points) {
      result.failure = "too few points";
      return result;
    }
    icp_.setInputSource(source);
    Cloud aligned;
    Eigen::Matrix4f transform = ToMatrix4(guess);
    if (coarse && options_.coarse_correspondence_distance_meters > 0.0) {
      icp_.setMaxCorrespondenceDistance(options_.coarse_correspondence_distance_meters);
      tree_->SetSearchRadius(options_.coarse_correspondence_distance_meters);
      icp_.align(aligned, transform);
      result.iterations += icp_.iterations();
      if (icp_.hasConverged()) transform = icp_.getFinalTransformation();
    }
    icp_.setMaxCorrespondenceDistance(options_.max_correspondence_distance_meters);
    tree_->SetSearchRadius(options_.max_correspondence_distance_meters);
    icp_.align(aligned, transform);
    result.iterations += icp_.iterations();
    result.converged = icp_.hasConverged();
    if (!result.converged) {
      result.failure = "did not converge";
      return result;
    }
    Pose2 solution = FromMatrix4(icp_.getFinalTransformation());
    if (options_.point_to_line_iterations > 0) solution = RefinePointToLine(*source, solution, &result);
    tree_->SetSearchRadius(options_.inlier_distance_meters);
    const InlierStructure structure = Evaluate(*source, solution, &result);
    if (options_.point_to_line_iterations > 0 && options_.weak_axis_keeps_guess_anisotropy > 0.0) {
      if (const auto axis = WeakAxis(structure)) {
        const Eigen::Vector2d slid = solution.translation() - guess.translation();
        const Eigen::Vector2d kept = solution.translation() - *axis * axis->dot(slid);
        solution = Pose2(kept.x(), kept.y(), solution.theta());
        Evaluate(*source, solution, &result);
        result.guess_kept_along = *axis;
      }
    }
    if (result.inlier_fraction < options_.min_inlier_fraction) {
      result.failure = "too few inliers";
      return result;
    }
    if (result.fitness_square_meters > options_.max_fitness_square_meters) {
      result.failure = "poor fitness";
      return result;
    }
    result.accepted = true;
    result.target_from_source = solution;
    return result;
  }

  Discrimination Discriminate(const Cloud& source, const Pose2& match, const Pose2& alternative, double margin_meters) {
    Discrimination out;
    if (!tree_) return out;
    tree_->SetSearchRadius(options_.inlier_distance_meters);
    const double inlier_sq = options_.inlier_distance_meters * options_.inlier_distance_meters;
    const double c = std::cos(match.theta()), s = std::sin(match.theta());
    const double ca = std::cos(alternative.theta()), sa = std::sin(alternative.theta());
    std::size_t line_inliers = 0;
    std::vector<Eigen::Vector2d> telling;  // in the target frame, at the match
    for (const PointT& p : source.points) {
      PointToLine term;
      if (!Associate(p, match, c, s, inlier_sq, &term) || !term.on_line) continue;
      ++line_inliers;
      const PointT& t = target_->points[index_[0]];
      const Eigen::Vector2d& n = *Normal(index_[0]);
      const double residual =
          n.x() * (ca * p.x - sa * p.y + alternative.x() - t.x) + n.y() * (sa * p.x + ca * p.y + alternative.y() - t.y);
      if (std::abs(residual) - std::abs(term.residual) > margin_meters) telling.emplace_back(t.x, t.y);
    }
    if (line_inliers == 0 || telling.empty()) return out;
    out.fraction = static_cast<double>(telling.size()) / static_cast<double>(line_inliers);
    // Robust to a few strays (a beam on a far wall beside a person): the coordinate-wise median
    // as the centre, and the 80th percentile of the distances from it.
    std::vector<double> xs, ys;
    for (const Eigen::Vector2d& q : telling) xs.push_back(q.x()), ys.push_back(q.y());
    const auto median = [](std::vector<double>& v) {
      std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
      return v[v.size() / 2];
    };
    const Eigen::Vector2d centre(median(xs), median(ys));
    std::vector<double> distances;
    for (const Eigen::Vector2d& q : telling) distances.push_back((q - centre).norm());
    const std::size_t k = (distances.size() * 4) / 5;
    std::nth_element(distances.begin(), distances.begin() + k, distances.end());
    out.extent_meters = 2.0 * distances[std::min(k, distances.size() - 1)];
    return out;
  }

 private:
  // One source point p against the target at `pose` (c, s: its cos and sin): the nearest target
  // point within the gate and, where that point lies on a line, the point-to-line residual
  // nᵀ (R p + t − q) with its Jacobian with respect to (x, y, θ).
  struct PointToLine {
    float sq_distance = 0.0f;
    bool on_line = false;
    double residual = 0.0;
    Eigen::Vector3d jacobian = Eigen::Vector3d::Zero();
  };
  bool Associate(const PointT& p, const Pose2& pose, double c, double s, double gate_sq, PointToLine* out) {
    PointT q;
    q.x = static_cast<float>(c * p.x - s * p.y + pose.x());
    q.y = static_cast<float>(s * p.x + c * p.y + pose.y());
    q.z = 0.0f;
    if (tree_->nearestKSearch(q, 1, index_, sq_distance_) < 1 || sq_distance_[0] > gate_sq) return false;
    out->sq_distance = sq_distance_[0];
    const Eigen::Vector2d* normal = Normal(index_[0]);
    out->on_line = normal != nullptr;
    if (!out->on_line) return true;
    const PointT& t = target_->points[index_[0]];
    out->residual = normal->x() * (q.x - t.x) + normal->y() * (q.y - t.y);
    out->jacobian = Eigen::Vector3d(normal->x(), normal->y(),
                                    normal->x() * (-s * p.x - c * p.y) + normal->y() * (c * p.x - s * p.y));
    return true;
  }

  // Gauss-Newton on  Σ ρ(nᵢᵀ (R pᵢ + t − qᵢ))  over (x, y, θ), ρ Huber, nᵢ the target line's
  // normal at the nearest target point qᵢ, associations renewed every step.
  Pose2 RefinePointToLine(const Cloud& source, Pose2 pose, MatchResult* result) {
    const double gate = options_.max_correspondence_distance_meters;
    const double huber = options_.point_to_line_huber_meters;
    for (int step = 0; step < options_.point_to_line_iterations; ++step) {
      const double c = std::cos(pose.theta()), s = std::sin(pose.theta());
      Eigen::Matrix3d hessian = Eigen::Matrix3d::Zero();
      Eigen::Vector3d gradient = Eigen::Vector3d::Zero();
      std::size_t used = 0;
      for (const PointT& p : source.points) {
        PointToLine term;
        if (!Associate(p, pose, c, s, gate * gate, &term) || !term.on_line) continue;
        const double residual = term.residual;
        const Eigen::Vector3d& jacobian = term.jacobian;
        const double weight = std::abs(residual) <= huber ? 1.0 : huber / std::abs(residual);
        hessian += weight * jacobian * jacobian.transpose();
        gradient += weight * residual * jacobian;
        ++used;
      }
      if (used < options_.min_points) break;
      // Levenberg-style damping keeps a step along a corridor's unconstrained axis small.
      hessian.diagonal() += Eigen::Vector3d::Constant(1e-6 * hessian.trace());
      const Eigen::Vector3d delta = -hessian.ldlt().solve(gradient);
      pose = Pose2::FromVector(pose.vector() + delta);
      ++result->iterations;
      if (delta.head<2>().norm() < 1e-5 && std::abs(delta.z()) < 1e-6) break;
    }
    return pose;
  }

  // What the inliers at a solution are made of, for WeakAxis: the translation block of the
  // point-to-line information, the inliers on lines, and those at corners or trunks.
  struct InlierStructure {
    Eigen::Matrix2d translation_information = Eigen::Matrix2d::Zero();
    std::size_t on_lines = 0, off_lines = 0;
  };

  // Inliers, fitness and the covariance of the solution from the Hessian of the point-to-line
  // cost  Σ (nᵢᵀ (R pᵢ + t − qᵢ))²  (Bengtsson & Baerveldt 2003; Censi 2007 for the caveats).
  InlierStructure Evaluate(const Cloud& source, const Pose2& solution, MatchResult* result) {
    const double c = std::cos(solution.theta()), s = std::sin(solution.theta());
    const double inlier_sq = options_.inlier_distance_meters * options_.inlier_distance_meters;
    Eigen::Matrix3d hessian = Eigen::Matrix3d::Zero();
    double sum_sq_distance = 0.0, sum_sq_residual = 0.0;
    std::size_t inliers = 0, line_inliers = 0;
    InlierStructure structure;
    for (const PointT& p : source.points) {
      PointToLine term;
      if (!Associate(p, solution, c, s, inlier_sq, &term)) continue;
      ++inliers;
      sum_sq_distance += term.sq_distance;
      if (!term.on_line) {
        if (normal_state_[index_[0]] == NormalState::kCorner) ++structure.off_lines;
        continue;
      }
      hessian += term.jacobian * term.jacobian.transpose();
      sum_sq_residual += term.residual * term.residual;
      ++line_inliers;
    }
    result->correspondences = inliers;
    result->inlier_fraction = static_cast<double>(inliers) / static_cast<double>(source.size());
    result->fitness_square_meters = inliers > 0 ? sum_sq_distance / static_cast<double>(inliers) : 0.0;

    const Eigen::Vector3d floor(options_.min_translation_stddev_meters, options_.min_translation_stddev_meters,
                                options_.min_rotation_stddev_radians);
    Eigen::Matrix3d covariance = floor.cwiseAbs2().asDiagonal();
    if (line_inliers > 3) {
      const double variance = sum_sq_residual / static_cast<double>(line_inliers - 3);
      // Eigen-decompose so that a direction the scan does not constrain (a corridor's axis) gets
      // a large but finite variance, at most covariance_scale (m² or rad²), not an infinite one.
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(hessian);
      const Eigen::Vector3d inverse_eigenvalues = eigen.eigenvalues().cwiseMax(variance).cwiseInverse();
      covariance += options_.covariance_scale * variance * eigen.eigenvectors() * inverse_eigenvalues.asDiagonal() *
                    eigen.eigenvectors().transpose();
    } else {
      covariance = Eigen::Vector3d(1.0, 1.0, 0.1).asDiagonal();  // nothing constrains the pose
    }
    result->covariance = covariance;
    structure.translation_information = hessian.topLeftCorner<2, 2>();
    structure.on_lines = line_inliers;
    return structure;
  }

  // The translation direction the scan leaves unconstrained at a solution (Evaluate's
  // structure): the weakest direction of the point-to-line information, if its stddev ratio is
  // above weak_axis_keeps_guess_anisotropy and no more than kMaxOffLineFraction of the inliers
  // are at corners or trunks (target points with no line through their neighbours, which the
  // point-to-line information misses: in a park they are half the scan, and they fix both
  // directions). Points with too few neighbours count for nothing: in a bare corridor those
  // are the sparse far returns, at the same distances ahead in every scan.
  std::optional<Eigen::Vector2d> WeakAxis(const InlierStructure& structure) const {
    if (static_cast<double>(structure.off_lines) >
        kMaxOffLineFraction * static_cast<double>(structure.on_lines + structure.off_lines))
      return std::nullopt;
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eigen(structure.translation_information);
    // Increasing order: the first eigenvalue is the weakest direction's information.
    const double weak = std::max(eigen.eigenvalues()(0), 0.0), strong = eigen.eigenvalues()(1);
    const double ratio = options_.weak_axis_keeps_guess_anisotropy;
    if (!(strong > 0.0) || weak * ratio * ratio >= strong) return std::nullopt;
    return Eigen::Vector2d(eigen.eigenvectors().col(0));
  }

  // Unit normal of the line through a target point and its neighbours, or nullptr where the
  // neighbourhood is not line-like (a corner, a lone point).
  const Eigen::Vector2d* Normal(int i) {
    if (normal_state_[i] == NormalState::kUnknown) {
      std::vector<int> neighbors;
      std::vector<float> sq_distances;
      normal_state_[i] = NormalState::kInvalid;
      const int found = tree_->radiusSearch(target_->points[i], options_.normal_radius_meters, neighbors, sq_distances,
                                            static_cast<unsigned int>(options_.normal_max_neighbors));
      if (found >= 4) {
        Eigen::Vector2d mean = Eigen::Vector2d::Zero();
        for (int k = 0; k < found; ++k)
          mean += Eigen::Vector2d(target_->points[neighbors[k]].x, target_->points[neighbors[k]].y);
        mean /= found;
        Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
        for (int k = 0; k < found; ++k) {
          const Eigen::Vector2d d =
              Eigen::Vector2d(target_->points[neighbors[k]].x, target_->points[neighbors[k]].y) - mean;
          scatter += d * d.transpose();
        }
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eigen(scatter);
        // Line-like: the spread across the line is small against the spread along it.
        if (eigen.eigenvalues()(0) < 0.1 * eigen.eigenvalues()(1)) {
          normals_[i] = eigen.eigenvectors().col(0);
          normal_state_[i] = NormalState::kValid;
        } else {
          normal_state_[i] = NormalState::kCorner;
        }
      }
    }
    return normal_state_[i] == NormalState::kValid ? &normals_[i] : nullptr;
  }

  const IcpOptions options_;
  PlanarIcp icp_;
  Cloud::ConstPtr target_;
  internal::PlanarGridSearch::Ptr tree_;
  std::vector<Eigen::Vector2d> normals_;
  std::vector<NormalState> normal_state_;
  std::vector<int> index_;  ///< scratch of Associate
  std::vector<float> sq_distance_;
};

IcpScanMatcher::IcpScanMatcher(const IcpOptions& options) : options_(options) {
  RequireOption(kOptions, options.max_correspondence_distance_meters > 0.0, "max_correspondence_distance_meters",
                "> 0");
  RequireOption(kOptions, options.coarse_correspondence_distance_meters >= 0.0, "coarse_correspondence_distance_meters",
                ">= 0");
  RequireOption(kOptions, options.max_iterations > 0, "max_iterations", "> 0");
  RequireOption(kOptions, options.transformation_epsilon >= 0.0, "transformation_epsilon", ">= 0");
  RequireOption(kOptions, options.min_points >= 3, "min_points", ">= 3");
  RequireOption(kOptions, options.inlier_distance_meters > 0.0, "inlier_distance_meters", "> 0");
  RequireOption(kOptions, options.min_inlier_fraction >= 0.0 && options.min_inlier_fraction <= 1.0,
                "min_inlier_fraction", "in [0, 1]");
  RequireOption(kOptions, options.max_fitness_square_meters > 0.0, "max_fitness_square_meters", "> 0");
  RequireOption(kOptions, options.point_to_line_iterations >= 0, "point_to_line_iterations", ">= 0");
  RequireOption(kOptions, options.point_to_line_huber_meters > 0.0, "point_to_line_huber_meters", "> 0");
  RequireOption(kOptions,
                options.weak_axis_keeps_guess_anisotropy == 0.0 || options.weak_axis_keeps_guess_anisotropy >= 1.0,
                "weak_axis_keeps_guess_anisotropy", "0 or >= 1");
  RequireOption(kOptions, options.normal_radius_meters > 0.0, "normal_radius_meters", "> 0");
  RequireOption(kOptions, options.normal_max_neighbors >= 4, "normal_max_neighbors", ">= 4");
  RequireOption(kOptions, options.covariance_scale > 0.0, "covariance_scale", "> 0");
  RequireOption(kOptions, options.min_translation_stddev_meters > 0.0, "min_translation_stddev_meters", "> 0");
  RequireOption(kOptions, options.min_rotation_stddev_radians > 0.0, "min_rotation_stddev_radians", "> 0");
  // PCL reports "not enough correspondences" on the console; the result struct says it instead.
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
  impl_ = std::make_unique<Impl>(options_);
}

IcpScanMatcher::~IcpScanMatcher() = default;

void IcpScanMatcher::setInputTarget(const Cloud::ConstPtr& target) { impl_->SetTarget(target); }

MatchResult IcpScanMatcher::Match(const Cloud::ConstPtr& source, const Pose2& initial_guess) {
  return impl_->Match(source, initial_guess, true);
}

MatchResult IcpScanMatcher::MatchNear(const Cloud::ConstPtr& source, const Pose2& initial_guess) {
  return impl_->Match(source, initial_guess, false);
}

Discrimination IcpScanMatcher::Discriminate(const Cloud& source, const Pose2& match, const Pose2& alternative,
                                            double margin_meters) {
  return impl_->Discriminate(source, match, alternative, margin_meters);
}

void AppendToCloud(const Points2f& points, const Pose2& target_from_points, std::size_t stride,
                   IcpScanMatcher::Cloud* cloud) {
  const Eigen::Matrix2f rotation = target_from_points.rotation().cast<float>();
  const Eigen::Vector2f translation = target_from_points.translation().cast<float>();
  for (std::size_t i = 0; i < points.size(); i += stride) {
    const Eigen::Vector2f q = rotation * points[i] + translation;
    cloud->points.emplace_back(q.x(), q.y(), 0.0f);
  }
  cloud->width = static_cast<std::uint32_t>(cloud->points.size());
  cloud->height = 1;
  cloud->is_dense = true;
}

IcpScanMatcher::Cloud::Ptr ToCloud(const Points2f& points) {
  auto cloud = std::make_shared<IcpScanMatcher::Cloud>();
  cloud->points.reserve(points.size());
  for (const Eigen::Vector2f& p : points) cloud->points.emplace_back(p.x(), p.y(), 0.0f);
  cloud->width = static_cast<std::uint32_t>(cloud->points.size());
  cloud->height = 1;
  return cloud;
}

}  // namespace raslam::registration
