#pragma once

#include <string>
#include <vector>

#include "raslam/core/pose2.hpp"

namespace raslam {

/// A pose at a time. `timestamp` is the exact text the pose is known by (the log's ipc_timestamp),
/// so that evaluation matches poses by string and never by rounding a number.
struct StampedPose {
  std::string timestamp;
  double time_seconds = 0.0;
  Pose2 pose;
};

using Trajectory = std::vector<StampedPose>;

/// A ground-truth relative pose (Kümmerle et al. 2009): the pose at `timestamp2` expressed in the
/// frame of the pose at `timestamp1`.
struct Relation {
  std::string timestamp1;
  std::string timestamp2;
  Pose2 first_from_second;
};

}  // namespace raslam
