#pragma once

#include <cstddef>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/StdVector>

#include "raslam/core/frame.hpp"
#include "raslam/core/pose2.hpp"

namespace raslam::ramf {

struct FeatureMapOptions {
  /// Association gate: squared Mahalanobis distance of the innovation, 2 degrees of freedom
  /// (9.21 is the 99 % point of χ²₂).
  double gate_chi_square = 9.21;
  /// Candidates come from a kd-tree radius search this wide around the observed position (m);
  /// the gate then decides.
  double search_radius_meters = 5.0;
  /// A new landmark is tentative until seen this many times; tentative landmarks do not enter
  /// the filter's likelihood.
  std::size_t confirm_observations = 3;
  /// A landmark inside the sensor's view (closer than view_range_meters, in front of the laser,
  /// and wide enough to be detected: it subtends at least min_miss_angular_width_radians, about
  /// 4 beams of 1°) that is not seen this many times more than it has been seen, is removed.
  std::size_t max_excess_misses = 5;
  double view_range_meters = 30.0;
  double min_miss_angular_width_radians = 0.07;
  /// Floor of the pose uncertainty that enters the observation noise (per axis): the filter's
  /// P is its belief given a map it takes as exact, so it is smaller than the error the map and
  /// the pose really share (metres, radians).
  double min_pose_stddev_meters = 0.02;
  double min_pose_stddev_radians = 0.005;
  /// Floor of a landmark's position uncertainty (per axis, metres): repeated sightings are not
  /// independent (the detector's error depends on the viewpoint), so the EKF's variance would
  /// otherwise shrink without bound and the feature term would overrule everything else.
  /// 0 = none (measured: BENCHMARKS.md).
  double min_landmark_stddev_meters = 0.0;
  /// Run the relative-absolute fusion (over the confirmed landmarks) every this many updates
  /// (0: never; also on request). Victoria Park: every 50 took 17 of 18 s of the run.
  std::size_t fusion_every_updates = 500;
  /// Pairs of landmarks farther apart than this are not kept in the relative map (m).
  double max_pair_distance_meters = 40.0;
};

struct Landmark {
  long id = 0;
  Eigen::Vector2d position = Eigen::Vector2d::Zero();        ///< map frame (m)
  Eigen::Matrix2d covariance = Eigen::Matrix2d::Identity();  ///< (m²)
  /// The observed radii weighted by their inverse variances, or their plain mean when the
  /// observations carry no radius variance (then radius_variance stays 0).
  double radius_meters = 0.0;
  double radius_variance = 0.0;  ///< (m²)
  /// How far the observed radii stray beyond their own noise (m²): the mean squared radius
  /// innovation minus its predicted variance, at least 0. A round trunk shows ~0; a door frame
  /// or a table leg fitted as a circle changes its radius with the viewpoint. It is added to the
  /// radius variance wherever the radius sharpens a centre.
  double radius_shape_variance() const;
  std::size_t times_seen = 0;
  std::size_t times_missed = 0;
  bool confirmed() const { return confirmed_; }

 private:
  friend class FeatureMap;
  bool confirmed_ = false;
  double radius_squared_innovations_ = 0.0;  ///< Σ (ρ − r)² over the radius updates
  double radius_predicted_variances_ = 0.0;  ///< Σ (σ_ρ² + σ_r²) over the same
  std::size_t radius_updates_ = 0;
};

/// The relative-absolute map filter (RAMF) of DESIGN step 5 over point landmarks (tree trunks):
///
/// - **Absolute map (AMF):** one 2-D EKF per landmark in the map frame; landmarks are
///   independent given the path, so an observation costs O(1). The observation in the map frame
///   is x ⊕ o; its noise is the observation's own covariance rotated into the map plus the pose
///   uncertainty P carried through the composition.
/// - **Relative map (RMF):** for every pair of landmarks seen in the same scan, the distance
///   between them, measured in the robot frame (independent of the pose and of odometry), in a
///   scalar Kalman filter per pair.
/// - **Fusion:** weighted least squares over the landmark positions that makes them agree with
///   the absolute estimates and with the relative distances (Gauss-Newton). The fused positions
///   replace the absolute means; the covariances stay the absolute ones, so that the relative
///   distances, already built from the same observations, are not counted as new evidence.
/// - **Association:** candidates from a FLANN kd-tree over the landmark positions, gated by the
///   Mahalanobis distance, nearest neighbour, each landmark used at most once per scan.
class FeatureMap {
 public:
  using Landmarks = std::vector<Landmark, Eigen::aligned_allocator<Landmark>>;

  /// Throws std::invalid_argument naming the offending option.
  explicit FeatureMap(const FeatureMapOptions& options = {});
  ~FeatureMap();
  FeatureMap(const FeatureMap&) = delete;
  FeatureMap& operator=(const FeatureMap&) = delete;

  /// For each observation, the index into landmarks() of the landmark it is associated with
  /// when the robot is at `map_from_robot`, or −1 (a new landmark, or none within the gate).
  std::vector<long> Associate(const std::vector<FeatureObservation>& observations,
                              const PoseGaussian& map_from_robot) const;

  /// Updates the map with the observations at the posterior pose: associated ones update their
  /// landmark (AMF) and the pair distances (RMF), the others start tentative landmarks; landmarks
  /// in view and not seen count a miss. `associations` are Associate's result for these
  /// observations (indices into landmarks() before this call). Runs the fusion every
  /// fusion_every_updates calls.
  void Update(const std::vector<FeatureObservation>& observations, const std::vector<long>& associations,
              const PoseGaussian& map_from_robot, const Pose2& robot_from_laser);

  /// `o` as an observation of `landmark`: its centre conditioned on the landmark's radius
  /// (GivenRadius) when both carry a radius variance, else `o` itself. The radius of one
  /// detection is poorly known and trades against the centre's range; the landmark's, averaged
  /// over many detections, pins it. Associate, Update and the filter's feature term use this.
  static FeatureObservation AsObservationOf(const FeatureObservation& o, const Landmark& landmark);

  /// Moves landmark `index` (into landmarks()) rigidly by `correction` (position ← correction ·
  /// position, covariance rotated with it): after a loop closure each landmark follows the
  /// keyframe it was last seen from. The pair distances are unchanged by a rigid move.
  void MoveLandmark(std::size_t index, const Pose2& correction);

  /// Adds a confirmed landmark saved by an earlier run (map_io::ReadLandmarksCsv), to go on mapping
  /// with it: it keeps its id, position, covariance, radius, radius variance and times seen; new
  /// landmarks get ids after the largest. It has no pair distances (the file keeps none). Throws
  /// std::invalid_argument for an id already in the map, a negative id, or a covariance that is
  /// not positive definite.
  void AddSaved(const Landmark& landmark);

  /// The relative-absolute fusion now; returns the number of Gauss-Newton iterations.
  int Fuse();

  const Landmarks& landmarks() const { return landmarks_; }
  std::size_t confirmed_count() const;
  std::size_t pair_count() const { return pairs_.size(); }
  std::size_t fusions() const { return fusions_; }
  const FeatureMapOptions& options() const { return options_; }

 private:
  struct Pair {
    double distance_meters = 0.0;
    double variance = 0.0;
    std::size_t count = 0;
  };
  struct Index;  // the FLANN kd-tree over landmark positions (src/)

  void RebuildIndex() const;
  /// The observation in the map frame and its covariance (observation + pose uncertainty).
  void ToMap(const FeatureObservation& o, const PoseGaussian& map_from_robot, Eigen::Vector2d* position,
             Eigen::Matrix2d* covariance) const;
  /// AMF: observation `o` (at `z` with covariance `r` in the map frame) measures landmark `l`'s
  /// position directly (H = I), and its radius.
  void UpdateLandmark(const FeatureObservation& o, const Eigen::Vector2d& z, const Eigen::Matrix2d& r,
                      Landmark* l) const;
  /// RMF: every pair seen together (landmark id, index into `used`) measures its distance, in the
  /// robot frame.
  void UpdatePairs(const std::vector<std::pair<long, std::size_t>>& seen_ids,
                   const std::vector<FeatureObservation>& used);
  /// Misses: the first `existing` landmarks not `seen`, in front of the laser and in range, count
  /// a miss; those missed too often are removed with their pairs.
  void CountMisses(const std::vector<bool>& seen, std::size_t existing, const Pose2& map_from_laser);

  const FeatureMapOptions options_;
  Landmarks landmarks_;
  std::map<std::pair<long, long>, Pair> pairs_;  ///< keyed by landmark ids, smaller first
  long next_id_ = 0;
  std::size_t updates_ = 0;
  std::size_t fusions_ = 0;
  mutable std::unique_ptr<Index> index_;
  mutable bool index_stale_ = true;
};

}  // namespace raslam::ramf
