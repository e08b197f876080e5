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
  const auto after = std::lower_bound(
      poses.begin(), poses.end(), time,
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

Pose2 AlignRigid2D(const std::vector<Eigen::Vector2d>& from,
                   const std::vector<Eigen::Vector2d>& to) {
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

AbsoluteTrajectoryErrors EvaluateAbsoluteTrajectory(const Trajectory& trajectory,
                                                    const std::vector<PositionFix>& fixes,
                                                    const AbsoluteTrajectoryOptions& options) {
  Validate(options);
  AbsoluteTrajectoryErrors result;
  result.fixes = fixes.size();

  std::vector<TimedPosition> poses;
  poses.reserve(trajectory.size());
  for (const StampedPose& stamped : trajectory) {
    poses.push_back({stamped.time_seconds, stamped.pose.translation()});
  }
  std::stable_sort(poses.begin(), poses.end(), [](const TimedPosition& a, const TimedPosition& b) {
    return a.time_seconds < b.time_seconds;
  });

  // 1. Pairs (trajectory position, fix) at the fix times inside the trajectory, in time order.
  std::vector<std::size_t> order(fixes.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return fixes[a].time_seconds < fixes[b].time_seconds;
  });
  std::vector<Eigen::Vector2d> estimated;
  std::vector<const PositionFix*> measured;
  for (const std::size_t i : order) {
    Eigen::Vector2d position;
    const double time = fixes[i].time_seconds;
    if (PositionAt(poses, time, options.max_interpolation_gap_seconds, &position)) {
      estimated.push_back(position);
      measured.push_back(&fixes[i]);
    } else {
      ++result.outside_trajectory;
    }
  }

  // 2. Speed gate against the last kept fix.
  std::vector<std::size_t> candidates;  // indices into estimated/measured
  for (std::size_t i = 0; i < measured.size(); ++i) {
    if (!candidates.empty()) {
      const PositionFix& last = *measured[candidates.back()];
      const double excess = std::max(
          0.0, (measured[i]->position_meters - last.position_meters).norm() -
                   options.speed_gate_allowance_meters);
      const double dt = measured[i]->time_seconds - last.time_seconds;
      const double speed = excess == 0.0 ? 0.0
                           : dt > 0.0    ? excess / dt
                                         : std::numeric_limits<double>::infinity();
      if (speed > options.max_speed_meters_per_second) {
        ++result.gated_by_speed;
        continue;
      }
    }
    candidates.push_back(i);
  }
  if (candidates.size() < 2) return result;

  // 3. and 4. Align, gate by residual, realign.
  const auto align = [&](const std::vector<bool>& in_use) {
    std::vector<Eigen::Vector2d> from;
    std::vector<Eigen::Vector2d> to;
    for (std::size_t k = 0; k < candidates.size(); ++k) {
      if (!in_use[k]) continue;
      from.push_back(estimated[candidates[k]]);
      to.push_back(measured[candidates[k]]->position_meters);
    }
    return AlignRigid2D(from, to);
  };
  const auto residual = [&](const Pose2& transform, std::size_t k) {
    return (transform * estimated[candidates[k]] - measured[candidates[k]]->position_meters).norm();
  };
  std::vector<bool> in_use(candidates.size(), true);
  Pose2 transform = align(in_use);
  for (int round = 0; round < options.residual_gate_rounds; ++round) {
    std::vector<double> residuals(candidates.size());
    std::vector<double> used_residuals;
    for (std::size_t k = 0; k < candidates.size(); ++k) {
      residuals[k] = residual(transform, k);
      if (in_use[k]) used_residuals.push_back(residuals[k]);
    }
    const double gate = std::max(options.residual_gate_factor * Median(used_residuals),
                                 options.min_residual_gate_meters);
    std::vector<bool> next(candidates.size());
    std::size_t count = 0;
    for (std::size_t k = 0; k < candidates.size(); ++k) {
      next[k] = residuals[k] <= gate;
      if (next[k]) ++count;
    }
    if (count < 2 || next == in_use) break;
    in_use = std::move(next);
    transform = align(in_use);
    ++result.residual_rounds;
  }

  std::vector<double> residuals;
  double sum = 0.0;
  double sum_squares = 0.0;
  for (std::size_t k = 0; k < candidates.size(); ++k) {
    if (!in_use[k]) {
      ++result.gated_by_residual;
      continue;
    }
    const double r = residual(transform, k);
    residuals.push_back(r);
    sum += r;
    sum_squares += r * r;
    result.max_meters = std::max(result.max_meters, r);
  }
  const double n = static_cast<double>(residuals.size());
  result.used = residuals.size();
  result.aligned = true;
  result.reference_from_trajectory = transform;
  result.rmse_meters = std::sqrt(sum_squares / n);
  result.mean_meters = sum / n;
  result.median_meters = Median(std::move(residuals));
  return result;
}

}  // namespace raslam::eval
