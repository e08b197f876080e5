#pragma once

#include <cstddef>
#include <memory>
#include <vector>

#include "raslam/core/frame.hpp"

// PCL's own forward declarations (point_types.h, point_cloud.h), repeated so that this header
// needs no PCL include; a caller that builds clouds includes PCL itself.
namespace pcl {
struct PointXYZ;
template <typename PointT>
class PointCloud;
}  // namespace pcl

namespace raslam::features {

/// Defaults are for a SICK LMS-class scanner (1 cm range noise, 0.5° or 1° beam spacing) in a
/// park or an orchard: trunks 10 cm to 1.2 m thick, seen up to 30 m away.
struct TreeExtractorOptions {
  // Segmentation: the scan is cut into runs of consecutive points.
  /// A new segment starts where two consecutive ranges differ by more than
  /// max_jump_meters + max_jump_range_fraction × (the nearer range). Across one trunk,
  /// consecutive ranges change by centimetres, and by less than the radius even next to the
  /// grazing edge of a large trunk close by; the fraction grows with the beam spacing at long
  /// range (0.3 m at 5 m, 0.6 m at 20 m). A trunk nearer than this to what stands behind it
  /// merges with it and is not reported.
  double max_jump_meters = 0.2;
  double max_jump_range_fraction = 0.02;
  /// A new segment starts where two consecutive points are farther apart in bearing than this
  /// (beams without a point between them). 0.05 rad (2.9°) lets one missing beam of a 1° scan
  /// pass; it must exceed the scan's angular step, or every point is its own segment.
  double max_bearing_gap_radians = 0.05;
  /// Points nearer than this are failed readings (lasers report a failure as 0) and are skipped
  /// without breaking the segment.
  double min_range_meters = 0.05;
  /// Points farther than this are ignored and break the segment: beyond 30 m a 1° beam spacing
  /// puts fewer than 4 points even on a 1 m trunk.
  double max_range_meters = 30.0;

  // Gates on a segment before any fitting.
  /// 3 points determine a circle exactly; a 4th leaves a residual to judge the fit by.
  std::size_t min_points = 4;
  /// A trunk of radius 0.6 m whose front is 0.8 m away spans 50°, about 100 beams at 0.5°;
  /// twice that leaves room for finer scans and bounds the cost of one fit.
  std::size_t max_points = 200;
  /// Chord from the first to the last point of the segment. A chord never exceeds the diameter,
  /// so the maximum is 2 × max_radius_meters plus 10 cm for noise; the minimum drops specks.
  double min_width_meters = 0.05;
  double max_width_meters = 1.3;

  // The circle.
  double min_radius_meters = 0.05;
  double max_radius_meters = 0.6;
  /// RANSAC (PCL's SampleConsensusModelCircle2D) counts a point as on the circle within this
  /// distance: 5 × the range noise.
  double max_point_residual_meters = 0.05;
  /// At least this fraction of the segment's points must be on the circle.
  double min_inlier_fraction = 0.8;
  /// RANSAC stops earlier once it is 99 % sure; segments have few points, so few are needed.
  int ransac_max_iterations = 100;
  /// RMS distance of the inliers to the refined circle: 3 × the range noise, for bark.
  double max_rms_residual_meters = 0.03;
  /// Straight pieces (walls, boards) are rejected when the best line explains the points
  /// nearly as well as the circle: the line's RMS distance must be at least this many times
  /// max(circle RMS, range_stddev_meters). Noise bends a short straight piece into an arc with
  /// an RMS only slightly below the line's; a trunk's points lie several noise levels off
  /// any line.
  double min_line_rms_ratio = 2.0;
  /// A trunk shows the laser an angular width of 2 asin(r / d) (radius r, centre range d). The
  /// points' angular extent plus one beam spacing, divided by that width, must lie within these
  /// bounds: 1 ± one beam for a trunk standing free, less when it is partly hidden; a circle much
  /// larger than the points' spread (a gently curved piece) falls below, and points spread
  /// wider than the circle can show (a poor fit) above.
  double min_arc_coverage = 0.5;
  double max_arc_coverage = 1.5;

  // Measurement noise of one point, for the covariance of the centre.
  double range_stddev_meters = 0.01;
  /// 0.1°: pointing error of one beam, a fraction of the angular step.
  double bearing_stddev_radians = 0.00175;
};

/// Why a segment was or was not reported as a tree, in the order the checks run.
enum class SegmentVerdict {
  kTree,
  kTooFewPoints,
  kTooManyPoints,
  kTooNarrow,
  kTooWide,
  kNoCircle,           ///< no circle could be fitted (collinear points, refinement failed)
  kTooFewInliers,      ///< fewer than min_inlier_fraction of the points lie on the circle
  kRadiusOutOfBounds,  ///< includes a straight piece, whose circle grows without bound
  kConcave,            ///< the centre is not behind the points: the inside of an arc
  kResidualTooLarge,
  kStraight,        ///< a line explains the points about as well as the circle
  kImplausibleArc,  ///< the points' angular extent does not fit the circle's silhouette
};

/// Lower-case name of the verdict, for messages ("tree", "concave", ...).
const char* ToString(SegmentVerdict verdict);

/// One segment of the last compute(): the indices of its first and last points in the input
/// cloud, its point count (points skipped inside it are not counted) and the verdict.
struct SegmentReport {
  std::size_t first_index = 0;
  std::size_t last_index = 0;
  std::size_t point_count = 0;
  SegmentVerdict verdict = SegmentVerdict::kTooFewPoints;
};

/// Extracts tree trunks (circles) from one planar laser scan.
///
/// The scan is cut into segments at range jumps, bearing gaps and beams without a point. In a
/// segment whose size and width could be a trunk, RANSAC over PCL's SampleConsensusModelCircle2D
/// picks the points on a circle; an algebraic (Kasa) fit of those starts Gauss-Newton on their
/// geometric distances. The circle is kept when its radius is within bounds, its centre lies behind the points (convex,
/// as seen from the laser), its residual is small, a line does not explain the points about as well, and the points
/// cover the angular width the circle shows the laser.
///
/// Everything is in the frame of the input (the laser frame for Extract()): a caller whose laser
/// is mounted off the robot origin maps center_robot into the robot frame. The covariance of the
/// centre is the range and bearing noise of every point propagated through the least-squares
/// fit (first order), scaled up by the reduced chi-square of the residuals when they are larger
/// than that noise predicts.
///
/// Follows PCL's conventions: setInputCloud() then compute().
class TreeExtractor {
 public:
  using PointT = pcl::PointXYZ;
  using Cloud = pcl::PointCloud<PointT>;
  /// The same type as Cloud::ConstPtr (std::shared_ptr since PCL 1.11), spelled so that this
  /// header needs no PCL include.
  using CloudConstPtr = std::shared_ptr<const Cloud>;
  using Ptr = std::shared_ptr<TreeExtractor>;
  using ConstPtr = std::shared_ptr<const TreeExtractor>;

  /// Throws std::invalid_argument naming the offending option.
  explicit TreeExtractor(const TreeExtractorOptions& options = {});

  /// The scan's points in beam order (laser frame, z ignored). A point whose x or y is not
  /// finite (a beam that saw nothing, kept in a cloud of one point per beam) breaks the segment.
  /// The cloud is shared, not copied.
  void setInputCloud(const CloudConstPtr& cloud);
  const CloudConstPtr& getInputCloud() const { return input_; }

  /// Clears `trees` and fills it with the trunks of the input cloud, in beam order; records
  /// why each segment was or was not a trunk in segments(). Throws std::logic_error when no
  /// input cloud was set.
  void compute(std::vector<FeatureObservation>& trees);

  /// The trunks of a raw scan: beam i at angle_min_radians + i × angle_increment_radians.
  /// Readings at or beyond scan.no_return_range_meters (when it is > 0) or beyond
  /// max_range_meters break segments; failed readings (not finite, or below min_range_meters)
  /// are skipped. Leaves the input cloud and segments() alone. Throws std::invalid_argument for a
  /// scan of more than one beam whose angle_increment_radians is zero or not finite.
  std::vector<FeatureObservation> Extract(const LaserScan& scan) const;

  /// One entry per segment of the last compute(), in beam order.
  const std::vector<SegmentReport>& segments() const { return segments_; }
  const TreeExtractorOptions& options() const { return options_; }

 private:
  const TreeExtractorOptions options_;
  CloudConstPtr input_;
  std::vector<SegmentReport> segments_;
};

}  // namespace raslam::features
