#include "raslam/eval/absolute_trajectory_error.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "raslam/core/require.hpp"
#include "raslam/eval/relation_metric.hpp"  // Median

namespace raslam::eval {
namespace {

constexpr const char* kOptions = "AbsoluteTrajectoryOptions";

void Validate(const AbsoluteTrajectoryOptions& o) {
  RequireOption(kOptions, o.max_speed_meters_per_second > 0.0, "max_speed_meters_per_second", "> 0");
  RequireOption(kOptions, o.speed_gate_allowance_meters >= 0.0 && std::isfinite(o.speed_gate_allowance_meters),
                "speed_gate_allowance_meters", ">= 0 and finite");
  RequireOption(kOptions, o.residual_gate_factor > 0.0, "residual_gate_factor", "> 0");
  RequireOption(kOptions, o.min_residual_gate_meters >= 0.0, "min_residual_gate_meters", ">= 0");
  RequireOption(kOptions, o.residual_gate_rounds >= 0, "residual_gate_rounds", ">= 0");
  RequireOption(kOptions, o.max_interpolation_gap_seconds >= 0.0, "max_interpolation_gap_seconds", ">= 0");
}

struct TimedPosition {
  double time_seconds;
  Eigen::Vector2d position;
};

// The trajectory's position at `time`, linear between the poses around it; false outside the
// span or across a gap longer than `max_gap_seconds`. `poses` is sorted by time.
bool PositionAt(const std::vector<TimedPosition>& poses, double time, double max_gap_seconds,
                Eigen::Vector2d* position) {
  if (poses.empty() || time < poses.front().time_seconds || time > poses.back().time_seconds) {
    return false;
  }
  const auto after = std::lower_bound(poses.begin(), poses.end(), time,
                                      [](const TimedPosition& pose, double t) { return pose.time_seconds < t; });
  if (after->time_seconds == time) {
    *position = after->position;
    return true;
  }
  const auto before = after - 1;
  const double span = after->time_seconds - before->time_seconds;
  if (span > max_gap_seconds) return false;
  const double w = (time - before->time_seconds) / span;
  *position = (1.0 - w) * before->position + w * after->position;
  return true;
}

}  // namespace

Pose2 AlignRigid2D(const std::vector<Eigen::Vector2d>& from, const std::vector<Eigen::Vector2d>& to) {
  if (from.size() != to.size()) {
    throw std::invalid_argument("AlignRigid2D: " + std::to_string(from.size()) + " points onto " +
                                std::to_string(to.size()));
  }
  if (from.empty()) return Pose2();
  Eigen::Vector2d from_centroid = Eigen::Vector2d::Zero();
  Eigen::Vector2d to_centroid = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < from.size(); ++i) {
    from_centroid += from[i];
    to_centroid += to[i];
  }
  from_centroid /= static_cast<double>(from.size());
  to_centroid /= static_cast<double>(to.size());
  // Σ|R a − b|² is least where Σ b · R a = cos θ Σ a · b + sin θ Σ a × b is greatest.
  double dot = 0.0;
  double cross = 0.0;
  for (std::size_t i = 0; i < from.size(); ++i) {
    const Eigen::Vector2d a = from[i] - from_centroid;
    const Eigen::Vector2d b = to[i] - to_centroid;
    dot += a.dot(b);
    cross += a.x() * b.y() - a.y() * b.x();
  }
  const double theta = (dot == 0.0 && cross == 0.0) ? 0.0 : std::atan2(cross, dot);
  const Pose2 rotation(0.0, 0.0, theta);
  const Eigen::Vector2d translation = to_centroid - rotation * from_centroid;
  return Pose2(translation.x(), translation.y(), theta);
}

namespace {

// The trajectory's positions, ordered by time (stable).
std::vector<TimedPosition> PositionsByTime(const Trajectory& trajectory) {
  std::vector<TimedPosition> poses;
  poses.reserve(trajectory.size());
  for (const StampedPose& stamped : trajectory) {
    poses.push_back({stamped.time_seconds, stamped.pose.translation()});
  }
  std::stable_sort(poses.begin(), poses.end(),
                   [](const TimedPosition& a, const TimedPosition& b) { return a.time_seconds < b.time_seconds; });
  return poses;
}

// Trajectory positions and the fixes they are compared with, pair i at the i-th fix's time.
struct PositionPairs {
  std::vector<Eigen::Vector2d> estimated;
  std::vector<const PositionFix*> measured;  ///< into the caller's fixes
  std::size_t size() const { return measured.size(); }
  void Add(const Eigen::Vector2d& position, const PositionFix* fix) {
    estimated.push_back(position);
    measured.push_back(fix);
  }
};

// Step 1: pairs at the fix times inside the trajectory, in time order (stable); counts the
// others in `outside`.
PositionPairs PairWithTrajectory(const std::vector<TimedPosition>& poses, const std::vector<PositionFix>& fixes,
                                 double max_gap_seconds, std::size_t* outside) {
  std::vector<std::size_t> order(fixes.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return fixes[a].time_seconds < fixes[b].time_seconds; });
  PositionPairs pairs;
  for (const std::size_t i : order) {
    Eigen::Vector2d position;
    const double time = fixes[i].time_seconds;
    if (PositionAt(poses, time, max_gap_seconds, &position)) {
      pairs.Add(position, &fixes[i]);
    } else {
      ++*outside;
    }
  }
  return pairs;
}

// Step 2: the pairs whose fix passes the speed gate against the last kept fix; counts the
// others in `gated`.
PositionPairs GateBySpeed(const PositionPairs& pairs, const AbsoluteTrajectoryOptions& options, std::size_t* gated) {
  PositionPairs kept;
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    if (!kept.measured.empty()) {
      const PositionFix& last = *kept.measured.back();
      const PositionFix& fix = *pairs.measured[i];
      const double excess =
          std::max(0.0, (fix.position_meters - last.position_meters).norm() - options.speed_gate_allowance_meters);
      const double dt = fix.time_seconds - last.time_seconds;
      const double speed = excess == 0.0 ? 0.0 : dt > 0.0 ? excess / dt : std::numeric_limits<double>::infinity();
      if (speed > options.max_speed_meters_per_second) {
        ++*gated;
        continue;
      }
    }
    kept.Add(pairs.estimated[i], pairs.measured[i]);
  }
  return kept;
}

// Step 3: the rigid alignment of the pairs in use.
Pose2 Align(const PositionPairs& pairs, const std::vector<bool>& in_use) {
  std::vector<Eigen::Vector2d> from;
  std::vector<Eigen::Vector2d> to;
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    if (!in_use[k]) continue;
    from.push_back(pairs.estimated[k]);
    to.push_back(pairs.measured[k]->position_meters);
  }
  return AlignRigid2D(from, to);
}

double Residual(const Pose2& reference_from_trajectory, const PositionPairs& pairs, std::size_t k) {
  return (reference_from_trajectory * pairs.estimated[k] - pairs.measured[k]->position_meters).norm();
}

// Step 4, one round: which pairs the residual gate keeps under `transform`, given those in use.
std::vector<bool> PassResidualGate(const PositionPairs& pairs, const std::vector<bool>& in_use, const Pose2& transform,
                                   const AbsoluteTrajectoryOptions& options) {
  std::vector<double> residuals(pairs.size());
  std::vector<double> used_residuals;
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    residuals[k] = Residual(transform, pairs, k);
    if (in_use[k]) used_residuals.push_back(residuals[k]);
  }
  const double gate = std::max(options.residual_gate_factor * Median(used_residuals), options.min_residual_gate_meters);
  std::vector<bool> next(pairs.size());
  for (std::size_t k = 0; k < pairs.size(); ++k) next[k] = residuals[k] <= gate;
  return next;
}

// Steps 3 and 4: aligns, then gates by residual and realigns up to residual_gate_rounds times.
// Returns the pairs in use; `transform` and `rounds` receive the final alignment and the
// realignments.
std::vector<bool> AlignAndGateByResidual(const PositionPairs& pairs, const AbsoluteTrajectoryOptions& options,
                                         Pose2* transform, int* rounds) {
  std::vector<bool> in_use(pairs.size(), true);
  *transform = Align(pairs, in_use);
  for (int round = 0; round < options.residual_gate_rounds; ++round) {
    std::vector<bool> next = PassResidualGate(pairs, in_use, *transform, options);
    const auto count = std::count(next.begin(), next.end(), true);
    if (count < 2 || next == in_use) break;
    in_use = std::move(next);
    *transform = Align(pairs, in_use);
    ++*rounds;
  }
  return in_use;
}

// The statistics of the residuals of the pairs in use under `transform`.
void Summarize(const PositionPairs& pairs, const std::vector<bool>& in_use, const Pose2& transform,
               AbsoluteTrajectoryErrors* result) {
  std::vector<double> residuals;
  double sum = 0.0;
  double sum_squares = 0.0;
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    if (!in_use[k]) {
      ++result->gated_by_residual;
      continue;
    }
    const double r = Residual(transform, pairs, k);
    residuals.push_back(r);
    sum += r;
    sum_squares += r * r;
    result->max_meters = std::max(result->max_meters, r);
  }
  const double n = static_cast<double>(residuals.size());
  result->used = residuals.size();
  result->aligned = true;
  result->reference_from_trajectory = transform;
  result->rmse_meters = std::sqrt(sum_squares / n);
  result->mean_meters = sum / n;
  result->median_meters = Median(std::move(residuals));
}

}  // namespace

AbsoluteTrajectoryErrors EvaluateAbsoluteTrajectory(const Trajectory& trajectory, const std::vector<PositionFix>& fixes,
                                                    const AbsoluteTrajectoryOptions& options) {
  Validate(options);
  AbsoluteTrajectoryErrors result;
  result.fixes = fixes.size();
  const PositionPairs inside = PairWithTrajectory(PositionsByTime(trajectory), fixes,
                                                  options.max_interpolation_gap_seconds, &result.outside_trajectory);
  const PositionPairs candidates = GateBySpeed(inside, options, &result.gated_by_speed);
  if (candidates.size() < 2) return result;
  Pose2 transform;
  const std::vector<bool> in_use = AlignAndGateByResidual(candidates, options, &transform, &result.residual_rounds);
  Summarize(candidates, in_use, transform, &result);
  return result;
}

}  // namespace raslam::eval
