#pragma once

#include <cstddef>
#include <vector>

#include "raslam/core/trajectory.hpp"

namespace raslam::eval {

/// Mean and (population) standard deviation of a set of values.
struct MeanStd {
  double mean = 0.0;
  double stddev = 0.0;
};

/// The median of `values`, the mean of the two middle ones for an even count; 0 for none.
double Median(std::vector<double> values);

/// The relation metric of Kümmerle et al. 2009 ("On measuring the accuracy of SLAM algorithms").
/// For each relation (t1, t2, δ*): δ = x_t1⁻¹ · x_t2 from the trajectory, error e = δ · δ*⁻¹;
/// the translational error is |trans(e)| and the rotational error |rot(e)|.
struct RelationErrors {
  std::size_t relations_used = 0;
  std::size_t relations_missing = 0;              ///< t1 or t2 not in the trajectory
  MeanStd translation_meters;                     ///< of |trans(e)|
  MeanStd translation_squared_square_meters;      ///< of |trans(e)|²
  MeanStd rotation_radians;                       ///< of |rot(e)|
  MeanStd rotation_squared_square_radians;        ///< of |rot(e)|²
  double translation_median_meters = 0.0;         ///< of |trans(e)|
  double translation_max_meters = 0.0;            ///< the largest |trans(e)|
  std::vector<double> translation_errors_meters;  ///< per used relation, in input order
  std::vector<double> rotation_errors_radians;
};

/// Matches relation timestamps to trajectory timestamps by exact string. Relations with a missing
/// end are counted and skipped; a timestamp repeated in the trajectory means its first pose. When
/// no relation can be used every statistic is 0.
RelationErrors EvaluateRelations(const std::vector<Relation>& relations, const Trajectory& trajectory);

}  // namespace raslam::eval
