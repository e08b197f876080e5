#include "raslam/features/tree_extractor.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/ransac.h>
#include <pcl/sample_consensus/sac_model_circle.h>
#include <Eigen/Cholesky>
#include <Eigen/LU>

#include "raslam/core/pose2.hpp"
#include "raslam/core/require.hpp"

namespace raslam::features {

static_assert(std::is_same_v<TreeExtractor::CloudConstPtr, TreeExtractor::Cloud::ConstPtr>,
              "TreeExtractor::CloudConstPtr must be PCL's Cloud::ConstPtr");

namespace {

using PointT = TreeExtractor::PointT;
using Cloud = TreeExtractor::Cloud;
using Points = std::vector<Eigen::Vector2d>;

// Below this RMS distance to their best line the points are collinear to float precision: every
// three-point sample is degenerate, and PCL's RANSAC would report that on the console.
constexpr double kCollinearRmsMeters = 1e-6;
constexpr int kMaxGaussNewtonIterations = 30;
constexpr double kGaussNewtonStepMeters = 1e-9;
constexpr int kMaxStepHalvings = 20;
// A straight piece drives the refined radius up without bound; past this multiple of the
// largest accepted radius the refinement stops and the radius is out of bounds.
constexpr double kRadiusCapFactor = 10.0;

constexpr const char* kOptions = "TreeExtractorOptions";

// PCL's circle model, with its sample check made silent and strict. PCL's own check prints an
// error for every collinear sample, and its three-point formula divides by the y-differences of
// consecutive samples, so a sample with an exactly horizontal chord yields NaN.
class CircleModel final : public pcl::SampleConsensusModelCircle2D<PointT> {
 public:
  using pcl::SampleConsensusModelCircle2D<PointT>::SampleConsensusModelCircle2D;

 protected:
  bool isSampleGood(const pcl::Indices& samples) const override {
    if (samples.size() != 3) return false;
    const PointT& a = (*input_)[samples[0]];
    const PointT& b = (*input_)[samples[1]];
    const PointT& c = (*input_)[samples[2]];
    const double abx = double{b.x} - a.x, aby = double{b.y} - a.y;
    const double bcx = double{c.x} - b.x, bcy = double{c.y} - b.y;
    if (aby == 0.0 || bcy == 0.0) return false;
    return std::abs(abx * bcy - aby * bcx) > 1e-10;  // twice the triangle's area, m²
  }
};

struct Circle {
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  double radius = 0.0;
};

// Residual of point p: e = |p - c| - ρ; its gradient in (cx, cy, ρ) is (-u, -1) with
// u = (p - c) / |p - c|.
Eigen::Vector3d ResidualGradient(const Eigen::Vector2d& unit_from_center) {
  return {-unit_from_center.x(), -unit_from_center.y(), -1.0};
}

enum class FitStatus { kConverged, kRadiusUnbounded, kFailed };

struct CircleFit {
  FitStatus status = FitStatus::kFailed;
  Circle circle;
  Eigen::Matrix3d normal_matrix = Eigen::Matrix3d::Zero();  ///< JᵀJ at the solution
  double sum_squared_residuals = 0.0;
};

double SumSquaredResiduals(const Points& points, const Circle& circle) {
  double sum = 0.0;
  for (const Eigen::Vector2d& p : points) {
    const double residual = (p - circle.center).norm() - circle.radius;
    sum += residual * residual;
  }
  return sum;
}

// Algebraic circle fit (Kasa 1976): least squares on x² + y² + D x + E y + F = 0, which is
// linear in (D, E, F); the centre is (-D/2, -E/2) and the radius² (D² + E²)/4 - F. Solved about
// the centroid to keep it well conditioned. It is biased towards small radii on short arcs, so
// it only starts the geometric fit.
std::optional<Circle> KasaCircle(const Points& points) {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const Eigen::Vector2d& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
  Eigen::Vector3d right = Eigen::Vector3d::Zero();
  for (const Eigen::Vector2d& p : points) {
    const Eigen::Vector2d d = p - mean;
    const Eigen::Vector3d row(d.x(), d.y(), 1.0);
    normal += row * row.transpose();
    right -= row * d.squaredNorm();
  }
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(normal);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) return std::nullopt;
  const Eigen::Vector3d def = ldlt.solve(right);
  const double radius_squared = 0.25 * def.head<2>().squaredNorm() - def.z();
  if (!def.allFinite() || !(radius_squared > 0.0)) return std::nullopt;
  Circle circle;
  circle.center = mean - 0.5 * def.head<2>();
  circle.radius = std::sqrt(radius_squared);
  return circle;
}

// Geometric least squares min Σ (|p_i - c| - ρ)² by Gauss-Newton from `circle`. Each step is
// halved until the cost does not grow: on a short, noisy arc the radius and the centre's range
// nearly trade off, and a full step can overshoot through ρ = 0 to the circle's mirror image.
CircleFit RefineCircle(const Points& points, Circle circle, double radius_cap) {
  CircleFit fit;
  double last_step = std::numeric_limits<double>::infinity();
  for (int iteration = 0; iteration <= kMaxGaussNewtonIterations; ++iteration) {
    Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
    Eigen::Vector3d gradient = Eigen::Vector3d::Zero();
    double sum_squared = 0.0;
    for (const Eigen::Vector2d& p : points) {
      const Eigen::Vector2d offset = p - circle.center;
      const double distance = offset.norm();
      if (!(distance > 1e-12)) return fit;
      const Eigen::Vector3d jacobian = ResidualGradient(offset / distance);
      const double residual = distance - circle.radius;
      normal += jacobian * jacobian.transpose();
      gradient += jacobian * residual;
      sum_squared += residual * residual;
    }
    const auto converged = [&]() {
      fit.status = FitStatus::kConverged;
      fit.circle = circle;
      fit.normal_matrix = normal;
      fit.sum_squared_residuals = sum_squared;
      return fit;
    };
    if (last_step < kGaussNewtonStepMeters) return converged();
    if (iteration == kMaxGaussNewtonIterations) return fit;
    const Eigen::LDLT<Eigen::Matrix3d> ldlt(normal);
    if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) return fit;
    const Eigen::Vector3d step = -ldlt.solve(gradient);
    if (!step.allFinite()) return fit;
    double scale = 1.0;
    Circle next;
    bool descended = false;
    for (int halving = 0; halving < kMaxStepHalvings && !descended; ++halving, scale *= 0.5) {
      next.center = circle.center + scale * step.head<2>();
      next.radius = circle.radius + scale * step.z();
      descended = next.radius > 0.0 && SumSquaredResiduals(points, next) <= sum_squared;
    }
    // No step along the Gauss-Newton direction lowers the cost: a minimum to rounding.
    if (!descended) return converged();
    if (next.radius > radius_cap) {
      fit.status = FitStatus::kRadiusUnbounded;
      return fit;
    }
    last_step = (next.center - circle.center).norm() + std::abs(next.radius - circle.radius);
    circle = next;
  }
  return fit;
}

// RMS perpendicular distance of the points to their total-least-squares line: the square root
// of the smaller eigenvalue of the scatter matrix over the count.
double LineRms(const Points& points) {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const Eigen::Vector2d& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  double sxx = 0.0, sxy = 0.0, syy = 0.0;
  for (const Eigen::Vector2d& p : points) {
    const Eigen::Vector2d d = p - mean;
    sxx += d.x() * d.x();
    sxy += d.x() * d.y();
    syy += d.y() * d.y();
  }
  const double half_trace = 0.5 * (sxx + syy);
  const double half_difference = 0.5 * (sxx - syy);
  const double smaller = half_trace - std::hypot(half_difference, sxy);
  return std::sqrt(std::max(smaller, 0.0) / static_cast<double>(points.size()));
}

// Covariance of (cx, cy, ρ). Point i has independent range and bearing noise, so its covariance
// is Σ_i = σ_r² a aᵀ + (r_i σ_φ)² t tᵀ (a along the beam, t across it) and its residual varies
// by s_i² = uᵢᵀ Σ_i uᵢ. To first order the Gauss-Newton solution moves by -(JᵀJ)⁻¹ Jᵀ δe, so
// Cov = (JᵀJ)⁻¹ (Σ s_i² J_iᵀ J_i) (JᵀJ)⁻¹. Residuals larger than the noise predicts (bark, a
// trunk that is not round) scale it by the reduced chi-square.
Eigen::Matrix3d CircleCovariance(const Points& points, const CircleFit& fit, const TreeExtractorOptions& options) {
  const double range_variance = options.range_stddev_meters * options.range_stddev_meters;
  const double bearing_variance = options.bearing_stddev_radians * options.bearing_stddev_radians;
  Eigen::Matrix3d middle = Eigen::Matrix3d::Zero();
  double predicted_sum = 0.0;
  for (const Eigen::Vector2d& p : points) {
    const double range = p.norm();
    const Eigen::Vector2d along = p / range;
    const Eigen::Vector2d across(-along.y(), along.x());
    const Eigen::Vector2d u = (p - fit.circle.center).normalized();
    const double u_along = u.dot(along), u_across = u.dot(across);
    const double variance = range_variance * u_along * u_along + range * range * bearing_variance * u_across * u_across;
    const Eigen::Vector3d jacobian = ResidualGradient(u);
    middle += variance * jacobian * jacobian.transpose();
    predicted_sum += variance;
  }
  const Eigen::Matrix3d inverse = fit.normal_matrix.inverse();
  Eigen::Matrix3d covariance = inverse * middle * inverse;
  const double n = static_cast<double>(points.size());
  if (n > 3.0 && predicted_sum > 0.0) {
    const double reduced_chi_square = (fit.sum_squared_residuals / (n - 3.0)) / (predicted_sum / n);
    covariance *= std::max(1.0, reduced_chi_square);
  }
  return covariance;
}

Eigen::Vector2d At(const Cloud& cloud, pcl::index_t index) { return {cloud[index].x, cloud[index].y}; }

// Why a segment fails a check, or nothing when it passes it.
using Rejection = std::optional<SegmentVerdict>;

Rejection CheckSizeAndWidth(const TreeExtractorOptions& options, const Cloud& cloud, const pcl::Indices& segment) {
  const std::size_t n = segment.size();
  if (n < options.min_points) return SegmentVerdict::kTooFewPoints;
  if (n > options.max_points) return SegmentVerdict::kTooManyPoints;
  const double width = (At(cloud, segment.back()) - At(cloud, segment.front())).norm();
  if (width < options.min_width_meters) return SegmentVerdict::kTooNarrow;
  if (width > options.max_width_meters) return SegmentVerdict::kTooWide;
  return std::nullopt;
}

bool IsCollinear(const Cloud& cloud, const pcl::Indices& segment) {
  Points points;
  points.reserve(segment.size());
  for (const pcl::index_t index : segment) points.push_back(At(cloud, index));
  return LineRms(points) < kCollinearRmsMeters;
}

// RANSAC over the segment's points only; the model's sampler is seeded with a constant, so the
// same scan gives the same trees. On success `inliers` holds the inliers' points and
// `ransac_circle` RANSAC's circle through three of them.
Rejection FindCircleInliers(const TreeExtractorOptions& options, const TreeExtractor::CloudConstPtr& cloud,
                            const pcl::Indices& segment, Points* inliers, Circle* ransac_circle) {
  const auto model = std::make_shared<CircleModel>(cloud, segment);
  pcl::RandomSampleConsensus<PointT> ransac(model, options.max_point_residual_meters);
  ransac.setMaxIterations(options.ransac_max_iterations);
  if (!ransac.computeModel()) return SegmentVerdict::kNoCircle;
  pcl::Indices inlier_indices;
  ransac.getInliers(inlier_indices);
  Eigen::VectorXf coefficients;
  ransac.getModelCoefficients(coefficients);
  if (inlier_indices.size() < 3 ||
      static_cast<double>(inlier_indices.size()) < options.min_inlier_fraction * segment.size()) {
    return SegmentVerdict::kTooFewInliers;
  }
  inliers->reserve(inlier_indices.size());
  for (const pcl::index_t index : inlier_indices) inliers->push_back(At(*cloud, index));
  ransac_circle->center = coefficients.head<2>().cast<double>();
  ransac_circle->radius = coefficients(2);
  return std::nullopt;
}

// The geometric fit starts from the algebraic fit of all inliers, or from RANSAC's circle
// when the algebraic fit is degenerate; its radius must lie within the options' bounds.
Rejection FitCircle(const TreeExtractorOptions& options, const Points& inliers, const Circle& ransac_circle,
                    CircleFit* fit) {
  Circle initial;
  if (const std::optional<Circle> kasa = KasaCircle(inliers)) {
    initial = *kasa;
  } else {
    initial = ransac_circle;
  }
  const double radius_cap = kRadiusCapFactor * options.max_radius_meters;
  if (!(initial.radius <= radius_cap)) return SegmentVerdict::kRadiusOutOfBounds;
  *fit = RefineCircle(inliers, initial, radius_cap);
  if (fit->status == FitStatus::kRadiusUnbounded) return SegmentVerdict::kRadiusOutOfBounds;
  if (fit->status != FitStatus::kConverged) return SegmentVerdict::kNoCircle;
  const Circle& circle = fit->circle;
  if (circle.radius < options.min_radius_meters || circle.radius > options.max_radius_meters) {
    return SegmentVerdict::kRadiusOutOfBounds;
  }
  return std::nullopt;
}

// Convex as seen from the laser: the laser is outside the circle and the centre lies behind
// the points. The inside of a round room or of an arched niche fails both.
bool IsConvexFromLaser(const Points& inliers, const Circle& circle, double center_range) {
  double mean_range = 0.0;
  for (const Eigen::Vector2d& p : inliers) mean_range += p.norm();
  mean_range /= static_cast<double>(inliers.size());
  return !(center_range <= circle.radius || center_range <= mean_range);
}

// The inliers lie close to the circle and clearly off a line.
Rejection CheckResiduals(const TreeExtractorOptions& options, const Points& inliers, const CircleFit& fit) {
  const double m = static_cast<double>(inliers.size());
  const double rms = std::sqrt(fit.sum_squared_residuals / m);
  if (rms > options.max_rms_residual_meters) return SegmentVerdict::kResidualTooLarge;
  if (LineRms(inliers) < options.min_line_rms_ratio * std::max(rms, options.range_stddev_meters)) {
    return SegmentVerdict::kStraight;
  }
  return std::nullopt;
}

// Angular extent of the inliers seen from the laser against the circle's silhouette.
bool IsPlausibleArc(const TreeExtractorOptions& options, const Points& inliers, const Circle& circle,
                    double center_range) {
  const double m = static_cast<double>(inliers.size());
  const Eigen::Vector2d& first = inliers.front();
  const Eigen::Vector2d& last = inliers.back();
  const double extent = std::abs(NormalizeAngle(std::atan2(last.y(), last.x()) - std::atan2(first.y(), first.x())));
  const double beam_spacing = extent / (m - 1.0);
  const double silhouette = 2.0 * std::asin(circle.radius / center_range);
  const double coverage = (extent + beam_spacing) / silhouette;
  return !(coverage < options.min_arc_coverage || coverage > options.max_arc_coverage);
}

void DescribeTree(const TreeExtractorOptions& options, const Points& inliers, const CircleFit& fit, double center_range,
                  FeatureObservation& tree) {
  const Circle& circle = fit.circle;
  tree.center_robot = circle.center;
  tree.range_meters = center_range;
  tree.bearing_radians = std::atan2(circle.center.y(), circle.center.x());
  tree.radius_meters = circle.radius;
  const Eigen::Matrix3d covariance = CircleCovariance(inliers, fit, options);
  tree.covariance = covariance.topLeftCorner<2, 2>();
  tree.radius_variance = covariance(2, 2);
  tree.center_radius_covariance = covariance.topRightCorner<2, 1>();
}

SegmentVerdict ClassifySegment(const TreeExtractorOptions& options, const TreeExtractor::CloudConstPtr& cloud,
                               const pcl::Indices& segment, FeatureObservation& tree) {
  if (const Rejection rejected = CheckSizeAndWidth(options, *cloud, segment)) return *rejected;
  if (IsCollinear(*cloud, segment)) return SegmentVerdict::kStraight;
  Points inliers;
  Circle ransac_circle;
  if (const Rejection rejected = FindCircleInliers(options, cloud, segment, &inliers, &ransac_circle)) {
    return *rejected;
  }
  CircleFit fit;
  if (const Rejection rejected = FitCircle(options, inliers, ransac_circle, &fit)) return *rejected;
  const double center_range = fit.circle.center.norm();
  if (!IsConvexFromLaser(inliers, fit.circle, center_range)) return SegmentVerdict::kConcave;
  if (const Rejection rejected = CheckResiduals(options, inliers, fit)) return *rejected;
  if (!IsPlausibleArc(options, inliers, fit.circle, center_range)) {
    return SegmentVerdict::kImplausibleArc;
  }
  DescribeTree(options, inliers, fit, center_range, tree);
  return SegmentVerdict::kTree;
}

// Cuts the cloud into segments (see TreeExtractorOptions) and classifies each one.
void ExtractTrees(const TreeExtractorOptions& options, const TreeExtractor::CloudConstPtr& cloud,
                  std::vector<FeatureObservation>& trees, std::vector<SegmentReport>* reports) {
  trees.clear();
  if (reports != nullptr) reports->clear();
  pcl::Indices segment;
  double previous_range = 0.0, previous_bearing = 0.0;
  const auto close_segment = [&]() {
    if (segment.empty()) return;
    FeatureObservation tree;
    const SegmentVerdict verdict = ClassifySegment(options, cloud, segment, tree);
    if (verdict == SegmentVerdict::kTree) trees.push_back(tree);
    if (reports != nullptr) {
      reports->push_back({static_cast<std::size_t>(segment.front()), static_cast<std::size_t>(segment.back()),
                          segment.size(), verdict});
    }
    segment.clear();
  };

  const auto size = static_cast<pcl::index_t>(cloud->size());
  for (pcl::index_t i = 0; i < size; ++i) {
    const PointT& point = (*cloud)[i];
    if (!std::isfinite(point.x) || !std::isfinite(point.y)) {
      close_segment();
      continue;
    }
    const double range = std::hypot(double{point.x}, double{point.y});
    if (range < options.min_range_meters) continue;
    if (range > options.max_range_meters) {
      close_segment();
      continue;
    }
    const double bearing = std::atan2(double{point.y}, double{point.x});
    if (!segment.empty()) {
      const double jump_limit =
          options.max_jump_meters + options.max_jump_range_fraction * std::min(range, previous_range);
      const bool jump = std::abs(range - previous_range) > jump_limit;
      const bool gap = std::abs(NormalizeAngle(bearing - previous_bearing)) > options.max_bearing_gap_radians;
      if (jump || gap) close_segment();
    }
    segment.push_back(i);
    previous_range = range;
    previous_bearing = bearing;
  }
  close_segment();
}

}  // namespace

const char* ToString(SegmentVerdict verdict) {
  switch (verdict) {
    case SegmentVerdict::kTree:
      return "tree";
    case SegmentVerdict::kTooFewPoints:
      return "too few points";
    case SegmentVerdict::kTooManyPoints:
      return "too many points";
    case SegmentVerdict::kTooNarrow:
      return "too narrow";
    case SegmentVerdict::kTooWide:
      return "too wide";
    case SegmentVerdict::kNoCircle:
      return "no circle";
    case SegmentVerdict::kTooFewInliers:
      return "too few inliers";
    case SegmentVerdict::kRadiusOutOfBounds:
      return "radius out of bounds";
    case SegmentVerdict::kConcave:
      return "concave";
    case SegmentVerdict::kResidualTooLarge:
      return "residual too large";
    case SegmentVerdict::kStraight:
      return "straight";
    case SegmentVerdict::kImplausibleArc:
      return "implausible arc";
  }
  return "unknown";
}

TreeExtractor::TreeExtractor(const TreeExtractorOptions& options) : options_(options) {
  const TreeExtractorOptions& o = options_;
  RequireOption(kOptions, o.max_jump_meters > 0.0 && std::isfinite(o.max_jump_meters), "max_jump_meters",
                "finite and > 0");
  RequireOption(kOptions, o.max_jump_range_fraction >= 0.0 && std::isfinite(o.max_jump_range_fraction),
                "max_jump_range_fraction", "finite and >= 0");
  RequireOption(kOptions, o.max_bearing_gap_radians > 0.0 && o.max_bearing_gap_radians < M_PI,
                "max_bearing_gap_radians", "in (0, pi)");
  RequireOption(kOptions, o.min_range_meters >= 0.0 && std::isfinite(o.min_range_meters), "min_range_meters",
                "finite and >= 0");
  RequireOption(kOptions, o.max_range_meters > o.min_range_meters, "max_range_meters", "> min_range_meters");
  RequireOption(kOptions, o.min_points >= 3, "min_points", ">= 3 (a circle needs 3 points)");
  RequireOption(kOptions, o.max_points >= o.min_points, "max_points", ">= min_points");
  RequireOption(kOptions, o.min_width_meters >= 0.0 && std::isfinite(o.min_width_meters), "min_width_meters",
                "finite and >= 0");
  RequireOption(kOptions, o.max_width_meters > o.min_width_meters && std::isfinite(o.max_width_meters),
                "max_width_meters", "finite and > min_width_meters");
  RequireOption(kOptions, o.min_radius_meters > 0.0 && std::isfinite(o.min_radius_meters), "min_radius_meters",
                "finite and > 0");
  RequireOption(kOptions, o.max_radius_meters > o.min_radius_meters && std::isfinite(o.max_radius_meters),
                "max_radius_meters", "finite and > min_radius_meters");
  RequireOption(kOptions, o.max_point_residual_meters > 0.0 && std::isfinite(o.max_point_residual_meters),
                "max_point_residual_meters", "finite and > 0");
  RequireOption(kOptions, o.min_inlier_fraction > 0.0 && o.min_inlier_fraction <= 1.0, "min_inlier_fraction",
                "in (0, 1]");
  RequireOption(kOptions, o.ransac_max_iterations >= 1, "ransac_max_iterations", ">= 1");
  RequireOption(kOptions, o.max_rms_residual_meters > 0.0 && std::isfinite(o.max_rms_residual_meters),
                "max_rms_residual_meters", "finite and > 0");
  RequireOption(kOptions, o.min_line_rms_ratio >= 0.0 && std::isfinite(o.min_line_rms_ratio), "min_line_rms_ratio",
                "finite and >= 0");
  RequireOption(kOptions, o.min_arc_coverage >= 0.0 && std::isfinite(o.min_arc_coverage), "min_arc_coverage",
                "finite and >= 0");
  RequireOption(kOptions, o.max_arc_coverage > o.min_arc_coverage && std::isfinite(o.max_arc_coverage),
                "max_arc_coverage", "finite and > min_arc_coverage");
  RequireOption(kOptions, o.range_stddev_meters > 0.0 && std::isfinite(o.range_stddev_meters), "range_stddev_meters",
                "finite and > 0");
  RequireOption(kOptions, o.bearing_stddev_radians >= 0.0 && std::isfinite(o.bearing_stddev_radians),
                "bearing_stddev_radians", "finite and >= 0");
}

void TreeExtractor::setInputCloud(const CloudConstPtr& cloud) { input_ = cloud; }

void TreeExtractor::compute(std::vector<FeatureObservation>& trees) {
  if (!input_) {
    throw std::logic_error("TreeExtractor::compute: no input cloud (call setInputCloud first)");
  }
  ExtractTrees(options_, input_, trees, &segments_);
}

std::vector<FeatureObservation> TreeExtractor::Extract(const LaserScan& scan) const {
  const double increment = scan.angle_increment_radians;
  if (scan.ranges_meters.size() > 1 && !(std::isfinite(increment) && increment != 0.0)) {
    throw std::invalid_argument("LaserScan.angle_increment_radians must be finite and non-zero");
  }
  if (!std::isfinite(scan.angle_min_radians)) {
    throw std::invalid_argument("LaserScan.angle_min_radians must be finite");
  }
  const float no_point = std::numeric_limits<float>::quiet_NaN();
  auto cloud = std::make_shared<Cloud>();
  cloud->reserve(scan.ranges_meters.size());
  for (std::size_t i = 0; i < scan.ranges_meters.size(); ++i) {
    const double range = scan.ranges_meters[i];
    if (!std::isfinite(range) || range < options_.min_range_meters) continue;
    const bool no_return = scan.no_return_range_meters > 0.0 && range >= scan.no_return_range_meters;
    if (no_return || range > options_.max_range_meters) {
      cloud->push_back(PointT(no_point, no_point, no_point));
      continue;
    }
    const double angle = scan.angle_min_radians + static_cast<double>(i) * increment;
    cloud->push_back(
        PointT(static_cast<float>(range * std::cos(angle)), static_cast<float>(range * std::sin(angle)), 0.0f));
  }
  cloud->is_dense = false;
  std::vector<FeatureObservation> trees;
  ExtractTrees(options_, cloud, trees, nullptr);
  return trees;
}

}  // namespace raslam::features
