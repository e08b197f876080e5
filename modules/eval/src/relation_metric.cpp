#include "raslam/eval/relation_metric.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <unordered_map>

namespace raslam::eval {
namespace {

// Two-pass population statistics, so the variance never comes out negative by cancellation.
MeanStd ComputeMeanStd(const std::vector<double>& values) {
  MeanStd out;
  if (values.empty()) return out;
  double sum = 0.0;
  for (const double v : values) sum += v;
  out.mean = sum / static_cast<double>(values.size());
  double squared_deviations = 0.0;
  for (const double v : values) squared_deviations += (v - out.mean) * (v - out.mean);
  out.stddev = std::sqrt(squared_deviations / static_cast<double>(values.size()));
  return out;
}

std::vector<double> Squares(const std::vector<double>& values) {
  std::vector<double> out;
  out.reserve(values.size());
  for (const double v : values) out.push_back(v * v);
  return out;
}

}  // namespace

double Median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  const std::size_t middle = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(middle), values.end());
  const double upper = values[middle];
  if (values.size() % 2 == 1) return upper;
  const double lower = *std::max_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(middle));
  return 0.5 * (lower + upper);
}

RelationErrors EvaluateRelations(const std::vector<Relation>& relations, const Trajectory& trajectory) {
  std::unordered_map<std::string, const Pose2*> pose_at;
  pose_at.reserve(trajectory.size());
  for (const StampedPose& stamped : trajectory) pose_at.emplace(stamped.timestamp, &stamped.pose);

  RelationErrors errors;
  for (const Relation& relation : relations) {
    const auto first = pose_at.find(relation.timestamp1);
    const auto second = pose_at.find(relation.timestamp2);
    if (first == pose_at.end() || second == pose_at.end()) {
      ++errors.relations_missing;
      continue;
    }
    // Kümmerle et al. 2009, relation error: δ = x_t1⁻¹ · x_t2, e = δ · δ*⁻¹ (in this order, as the
    // Freiburg metricEvaluator composes it).
    const Pose2 delta = Between(*first->second, *second->second);
    const Pose2 error = delta * relation.first_from_second.inverse();
    errors.translation_errors_meters.push_back(error.translation().norm());
    errors.rotation_errors_radians.push_back(std::abs(NormalizeAngle(error.theta())));
    ++errors.relations_used;
  }

  errors.translation_meters = ComputeMeanStd(errors.translation_errors_meters);
  errors.translation_squared_square_meters = ComputeMeanStd(Squares(errors.translation_errors_meters));
  errors.translation_median_meters = Median(errors.translation_errors_meters);
  if (!errors.translation_errors_meters.empty()) {
    errors.translation_max_meters =
        *std::max_element(errors.translation_errors_meters.begin(), errors.translation_errors_meters.end());
  }
  errors.rotation_radians = ComputeMeanStd(errors.rotation_errors_radians);
  errors.rotation_squared_square_radians = ComputeMeanStd(Squares(errors.rotation_errors_radians));
  return errors;
}

}  // namespace raslam::eval
