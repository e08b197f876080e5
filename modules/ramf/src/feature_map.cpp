#include "raslam/ramf/feature_map.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>
#include <string>
#include <tuple>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <Eigen/SparseCholesky>
#include <flann/flann.hpp>

namespace raslam::ramf {
namespace {

std::pair<long, long> PairKey(long a, long b) { return a < b ? std::make_pair(a, b) : std::make_pair(b, a); }

}  // namespace

struct FeatureMap::Index {
  std::vector<double> positions;  ///< row-major, one landmark a row
  std::unique_ptr<flann::Index<flann::L2_Simple<double>>> tree;
};

FeatureMap::FeatureMap(const FeatureMapOptions& options) : options_(options), index_(std::make_unique<Index>()) {
  if (!(options.gate_chi_square > 0.0)) throw std::invalid_argument("FeatureMapOptions.gate_chi_square must be > 0");
  if (!(options.search_radius_meters > 0.0))
    throw std::invalid_argument("FeatureMapOptions.search_radius_meters must be > 0");
  if (options.confirm_observations < 1)
    throw std::invalid_argument("FeatureMapOptions.confirm_observations must be >= 1");
  if (!(options.min_miss_angular_width_radians >= 0.0))
    throw std::invalid_argument("FeatureMapOptions.min_miss_angular_width_radians must be >= 0");
  if (!(options.min_pose_stddev_meters >= 0.0) || !(options.min_pose_stddev_radians >= 0.0))
    throw std::invalid_argument("FeatureMapOptions.min_pose_stddev_* must be >= 0");
  if (!(options.view_range_meters > 0.0))
    throw std::invalid_argument("FeatureMapOptions.view_range_meters must be > 0");
  if (!(options.max_pair_distance_meters > 0.0))
    throw std::invalid_argument("FeatureMapOptions.max_pair_distance_meters must be > 0");
}

FeatureMap::~FeatureMap() = default;

std::size_t FeatureMap::confirmed_count() const {
  return static_cast<std::size_t>(
      std::count_if(landmarks_.begin(), landmarks_.end(), [](const Landmark& l) { return l.confirmed(); }));
}

void FeatureMap::RebuildIndex() const {
  if (!index_stale_) return;
  index_->tree.reset();
  index_->positions.clear();
  for (const Landmark& l : landmarks_) {
    index_->positions.push_back(l.position.x());
    index_->positions.push_back(l.position.y());
  }
  if (!landmarks_.empty()) {
    const flann::Matrix<double> data(index_->positions.data(), landmarks_.size(), 2);
    index_->tree = std::make_unique<flann::Index<flann::L2_Simple<double>>>(data, flann::KDTreeSingleIndexParams(8));
    index_->tree->buildIndex();
  }
  index_stale_ = false;
}

void FeatureMap::ToMap(const FeatureObservation& o, const PoseGaussian& map_from_robot, Eigen::Vector2d* position,
                       Eigen::Matrix2d* covariance) const {
  const Pose2& x = map_from_robot.mean;
  const Eigen::Matrix2d rotation = x.rotation();
  *position = rotation * o.center_robot + x.translation();
  // ∂(R o + t)/∂(x, y, θ) = [I | R' o], R' = dR/dθ.
  Eigen::Matrix<double, 2, 3> jacobian;
  jacobian << Eigen::Matrix2d::Identity(),
      (Eigen::Matrix2d() << 0.0, -1.0, 1.0, 0.0).finished() * rotation * o.center_robot;
  Eigen::Matrix3d pose_covariance = map_from_robot.covariance;
  const double t2 = options_.min_pose_stddev_meters * options_.min_pose_stddev_meters;
  const double r2 = options_.min_pose_stddev_radians * options_.min_pose_stddev_radians;
  pose_covariance(0, 0) = std::max(pose_covariance(0, 0), t2);
  pose_covariance(1, 1) = std::max(pose_covariance(1, 1), t2);
  pose_covariance(2, 2) = std::max(pose_covariance(2, 2), r2);
  *covariance = rotation * o.covariance * rotation.transpose() + jacobian * pose_covariance * jacobian.transpose();
}

double Landmark::radius_shape_variance() const {
  if (radius_updates_ == 0) return 0.0;
  return std::max(0.0,
                  (radius_squared_innovations_ - radius_predicted_variances_) / static_cast<double>(radius_updates_));
}

FeatureObservation FeatureMap::AsObservationOf(const FeatureObservation& o, const Landmark& landmark) {
  if (!(landmark.radius_variance > 0.0)) return o;
  return GivenRadius(o, landmark.radius_meters, landmark.radius_variance + landmark.radius_shape_variance());
}

std::vector<long> FeatureMap::Associate(const std::vector<FeatureObservation>& observations,
                                        const PoseGaussian& map_from_robot) const {
  std::vector<long> result(observations.size(), -1);
  if (landmarks_.empty() || observations.empty()) return result;
  RebuildIndex();
  // Every (observation, candidate) pair inside the gate, then greedily by distance, each
  // landmark and each observation used once.
  std::vector<std::tuple<double, std::size_t, std::size_t>> gated;
  std::vector<double> query(2);
  std::vector<std::vector<std::size_t>> indices;
  std::vector<std::vector<double>> distances;
  for (std::size_t i = 0; i < observations.size(); ++i) {
    Eigen::Vector2d z;
    Eigen::Matrix2d z_covariance;
    ToMap(observations[i], map_from_robot, &z, &z_covariance);
    query[0] = z.x();
    query[1] = z.y();
    const flann::Matrix<double> q(query.data(), 1, 2);
    index_->tree->radiusSearch(q, indices, distances,
                               static_cast<float>(options_.search_radius_meters * options_.search_radius_meters),
                               flann::SearchParams(flann::FLANN_CHECKS_UNLIMITED));
    for (const std::size_t j : indices[0]) {
      const Landmark& l = landmarks_[j];
      // Each candidate is tested with the centre its own radius implies.
      ToMap(AsObservationOf(observations[i], l), map_from_robot, &z, &z_covariance);
      const Eigen::Vector2d innovation = z - l.position;
      const double d2 = innovation.dot((z_covariance + l.covariance).ldlt().solve(innovation));
      if (d2 <= options_.gate_chi_square) gated.emplace_back(d2, i, j);
    }
  }
  std::sort(gated.begin(), gated.end());
  std::vector<bool> landmark_used(landmarks_.size(), false);
  for (const auto& [d2, i, j] : gated) {
    if (result[i] >= 0 || landmark_used[j]) continue;
    result[i] = static_cast<long>(j);
    landmark_used[j] = true;
  }
  return result;
}

void FeatureMap::Update(const std::vector<FeatureObservation>& observations, const std::vector<long>& associations,
                        const PoseGaussian& map_from_robot, const Pose2& robot_from_laser) {
  if (associations.size() != observations.size())
    throw std::invalid_argument("FeatureMap::Update: one association per observation is needed");
  std::vector<bool> seen(landmarks_.size(), false);
  std::vector<std::pair<long, std::size_t>> seen_ids;  // landmark id, observation index
  const std::size_t existing = landmarks_.size();
  // Each observation as used: with its centre sharpened by its landmark's radius.
  std::vector<FeatureObservation> used(observations);
  for (std::size_t i = 0; i < observations.size(); ++i) {
    const FeatureObservation& o = observations[i];
    const long a = associations[i];
    if (a >= static_cast<long>(existing)) throw std::invalid_argument("FeatureMap::Update: association out of range");
    if (a >= 0) used[i] = AsObservationOf(o, landmarks_[static_cast<std::size_t>(a)]);
    Eigen::Vector2d z;
    Eigen::Matrix2d r;
    ToMap(used[i], map_from_robot, &z, &r);
    if (a >= 0) {
      Landmark& l = landmarks_[static_cast<std::size_t>(a)];
      UpdateLandmark(o, z, r, &l);
      seen[static_cast<std::size_t>(a)] = true;
      seen_ids.emplace_back(l.id, i);
    } else {
      Landmark l;
      l.id = next_id_++;
      l.position = z;
      l.covariance = r;
      l.radius_meters = o.radius_meters;
      l.radius_variance = o.radius_variance;
      l.times_seen = 1;
      l.confirmed_ = options_.confirm_observations <= 1;
      landmarks_.push_back(l);
      seen_ids.emplace_back(l.id, i);
    }
  }
  UpdatePairs(seen_ids, used);
  CountMisses(seen, existing, map_from_robot.mean * robot_from_laser);
  index_stale_ = true;
  ++updates_;
  if (options_.fusion_every_updates > 0 && updates_ % options_.fusion_every_updates == 0) Fuse();
}

void FeatureMap::UpdateLandmark(const FeatureObservation& o, const Eigen::Vector2d& z, const Eigen::Matrix2d& r,
                                Landmark* l) const {
  const Eigen::Matrix2d gain = l->covariance * (l->covariance + r).inverse();
  l->position += gain * (z - l->position);
  l->covariance = (Eigen::Matrix2d::Identity() - gain) * l->covariance;
  l->covariance = 0.5 * (l->covariance + l->covariance.transpose()).eval();
  const double floor = options_.min_landmark_stddev_meters * options_.min_landmark_stddev_meters;
  l->covariance(0, 0) = std::max(l->covariance(0, 0), floor);
  l->covariance(1, 1) = std::max(l->covariance(1, 1), floor);
  ++l->times_seen;
  if (l->radius_variance > 0.0 && o.radius_variance > 0.0) {
    const double innovation = o.radius_meters - l->radius_meters;
    const double noise = o.radius_variance + l->radius_shape_variance();
    l->radius_squared_innovations_ += innovation * innovation;
    l->radius_predicted_variances_ += o.radius_variance + l->radius_variance;
    ++l->radius_updates_;
    const double radius_gain = l->radius_variance / (l->radius_variance + noise);
    l->radius_meters += radius_gain * innovation;
    l->radius_variance *= 1.0 - radius_gain;
  } else {
    l->radius_meters += (o.radius_meters - l->radius_meters) / static_cast<double>(l->times_seen);
  }
  if (l->times_seen >= options_.confirm_observations) l->confirmed_ = true;
}

void FeatureMap::UpdatePairs(const std::vector<std::pair<long, std::size_t>>& seen_ids,
                             const std::vector<FeatureObservation>& used) {
  for (std::size_t p = 0; p < seen_ids.size(); ++p) {
    for (std::size_t q = p + 1; q < seen_ids.size(); ++q) {
      const FeatureObservation& a = used[seen_ids[p].second];
      const FeatureObservation& b = used[seen_ids[q].second];
      const Eigen::Vector2d d = b.center_robot - a.center_robot;
      const double distance = d.norm();
      if (!(distance > 1e-6) || distance > options_.max_pair_distance_meters) continue;
      const Eigen::Vector2d u = d / distance;
      const double variance = u.dot((a.covariance + b.covariance) * u);
      Pair& pair = pairs_[PairKey(seen_ids[p].first, seen_ids[q].first)];
      if (pair.count == 0) {
        pair.distance_meters = distance;
        pair.variance = variance;
      } else {
        const double gain = pair.variance / (pair.variance + variance);
        pair.distance_meters += gain * (distance - pair.distance_meters);
        pair.variance *= 1.0 - gain;
      }
      ++pair.count;
    }
  }
}

void FeatureMap::CountMisses(const std::vector<bool>& seen, std::size_t existing, const Pose2& map_from_laser) {
  const Pose2 laser_from_map = map_from_laser.inverse();
  std::vector<long> removed;
  for (std::size_t j = 0; j < existing; ++j) {
    if (seen[j]) continue;
    const Eigen::Vector2d in_laser = laser_from_map * landmarks_[j].position;
    const double range = in_laser.norm();
    if (in_laser.x() <= 0.0 || range > options_.view_range_meters) continue;
    Landmark& l = landmarks_[j];
    if (2.0 * std::atan2(l.radius_meters, range) < options_.min_miss_angular_width_radians) continue;
    ++l.times_missed;
    if (l.times_missed >= l.times_seen + options_.max_excess_misses) removed.push_back(l.id);
  }
  if (!removed.empty()) {
    std::sort(removed.begin(), removed.end());
    const auto gone = [&](long id) { return std::binary_search(removed.begin(), removed.end(), id); };
    landmarks_.erase(
        std::remove_if(landmarks_.begin(), landmarks_.end(), [&](const Landmark& l) { return gone(l.id); }),
        landmarks_.end());
    for (auto it = pairs_.begin(); it != pairs_.end();)
      it = (gone(it->first.first) || gone(it->first.second)) ? pairs_.erase(it) : std::next(it);
  }
}

void FeatureMap::MoveLandmark(std::size_t index, const Pose2& correction) {
  if (index >= landmarks_.size()) throw std::out_of_range("FeatureMap::MoveLandmark: no such landmark");
  Landmark& l = landmarks_[index];
  const Eigen::Matrix2d rotation = correction.rotation();
  l.position = correction * l.position;
  l.covariance = rotation * l.covariance * rotation.transpose();
  index_stale_ = true;
}

int FeatureMap::Fuse() {
  if (pairs_.empty()) return 0;
  // The confirmed landmarks take part (tentative ones may still be clutter); `members` maps a
  // variable to its landmark.
  std::map<long, std::size_t> slot;  // landmark id -> variable
  std::vector<std::size_t> members;
  for (std::size_t j = 0; j < landmarks_.size(); ++j) {
    if (!landmarks_[j].confirmed()) continue;
    slot[landmarks_[j].id] = members.size();
    members.push_back(j);
  }
  const std::size_t n = members.size();
  if (n < 2) return 0;
  std::vector<Eigen::Matrix2d, Eigen::aligned_allocator<Eigen::Matrix2d>> information(n);
  Eigen::VectorXd absolute(2 * n), p(2 * n);
  for (std::size_t v = 0; v < n; ++v) {
    information[v] = landmarks_[members[v]].covariance.inverse();
    absolute.segment<2>(2 * v) = landmarks_[members[v]].position;
  }
  p = absolute;
  int iterations = 0;
  for (; iterations < 5; ++iterations) {
    std::vector<Eigen::Triplet<double>> triplets;
    Eigen::VectorXd gradient = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(2 * n));
    const auto add_block = [&](std::size_t r, std::size_t c, const Eigen::Matrix2d& block) {
      for (int a = 0; a < 2; ++a)
        for (int b = 0; b < 2; ++b)
          triplets.emplace_back(static_cast<int>(2 * r) + a, static_cast<int>(2 * c) + b, block(a, b));
    };
    // The absolute estimates: (pᵢ − aᵢ)ᵀ Σᵢ⁻¹ (pᵢ − aᵢ).
    for (std::size_t v = 0; v < n; ++v) {
      add_block(v, v, information[v]);
      gradient.segment<2>(2 * v) += information[v] * (p.segment<2>(2 * v) - absolute.segment<2>(2 * v));
    }
    // The relative distances: (|pᵢ − pⱼ| − dᵢⱼ)² / σᵢⱼ².
    for (const auto& [key, pair] : pairs_) {
      const auto a = slot.find(key.first), b = slot.find(key.second);
      if (a == slot.end() || b == slot.end()) continue;
      const std::size_t i = a->second, j = b->second;
      const Eigen::Vector2d d = p.segment<2>(2 * j) - p.segment<2>(2 * i);
      const double length = d.norm();
      if (!(length > 1e-9)) continue;
      const Eigen::Vector2d u = d / length;
      const double w = 1.0 / pair.variance, residual = length - pair.distance_meters;
      const Eigen::Matrix2d block = w * u * u.transpose();
      add_block(i, i, block);
      add_block(j, j, block);
      add_block(i, j, -block);
      add_block(j, i, -block);
      gradient.segment<2>(2 * i) -= w * residual * u;
      gradient.segment<2>(2 * j) += w * residual * u;
    }
    Eigen::SparseMatrix<double> hessian(static_cast<Eigen::Index>(2 * n), static_cast<Eigen::Index>(2 * n));
    hessian.setFromTriplets(triplets.begin(), triplets.end());
    const Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(hessian);
    if (solver.info() != Eigen::Success) break;
    const Eigen::VectorXd delta = -solver.solve(gradient);
    p += delta;
    if (delta.lpNorm<Eigen::Infinity>() < 1e-6) {
      ++iterations;
      break;
    }
  }
  for (std::size_t v = 0; v < n; ++v) landmarks_[members[v]].position = p.segment<2>(2 * v);
  index_stale_ = true;
  ++fusions_;
  return iterations;
}

void FeatureMap::AddSaved(const Landmark& landmark) {
  if (landmark.id < 0) throw std::invalid_argument("FeatureMap::AddSaved: negative landmark id");
  for (const Landmark& l : landmarks_)
    if (l.id == landmark.id)
      throw std::invalid_argument("FeatureMap::AddSaved: landmark " + std::to_string(landmark.id) +
                                  " is already in the map");
  const Eigen::LLT<Eigen::Matrix2d> factor(landmark.covariance);
  if (!landmark.position.allFinite() || factor.info() != Eigen::Success)
    throw std::invalid_argument("FeatureMap::AddSaved: landmark " + std::to_string(landmark.id) +
                                " has a non-finite position or a covariance that is not positive definite");
  Landmark added = landmark;
  added.confirmed_ = true;
  landmarks_.push_back(added);
  next_id_ = std::max(next_id_, landmark.id + 1);
  index_stale_ = true;
}

}  // namespace raslam::ramf
