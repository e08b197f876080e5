// Example 01: matching two laser scans.
//
// Scan matching answers one question: given two scans taken from nearby poses, where was the
// robot at the second scan, seen from the first? This walkthrough takes two scans of a simulated
// building, aligns them with raslam's planar ICP, and compares the answer with the true motion.
//
//   raslam_example_01_scan_matching [FIRST.pcd SECOND.pcd [FIRST_FROM_SECOND.txt]]
//
// Without arguments it reads the fixtures in tests/data/registration of the source tree.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <fstream>
#include <memory>
#include <string>

#include <raslam/raslam.hpp>

namespace {

using Cloud = raslam::registration::IcpScanMatcher::Cloud;

double Degrees(double radians) { return radians * 180.0 / M_PI; }

}  // namespace

int main(int argc, char** argv) try {
  const std::string dir = std::string(RASLAM_SOURCE_DIR) + "/tests/data/registration";
  const std::string first_path = argc > 1 ? argv[1] : dir + "/scan_first.pcd";
  const std::string second_path = argc > 2 ? argv[2] : dir + "/scan_second.pcd";
  const std::string truth_path = argc > 3 ? argv[3] : argc > 1 ? "" : dir + "/first_from_second.txt";

  // 1. Load the scans. Each is a set of points in the frame of the robot that took it: x forward,
  //    y to the left, metres. The two frames differ by the motion we are looking for.
  //    The matcher works on PCL clouds; registration::ToCloud puts the planar points at z = 0.
  const Cloud::Ptr first = raslam::registration::ToCloud(raslam::io::ReadPcdScan(first_path));
  const Cloud::Ptr second = raslam::registration::ToCloud(raslam::io::ReadPcdScan(second_path));
  std::printf("1. first scan: %zu points, second scan: %zu points\n", first->size(), second->size());

  // 2. Give the matcher its target, the scan we align *to*. It builds a kd-tree of the target
  //    once, so many sources can be matched against one target cheaply. Default options suit a
  //    1-degree indoor laser; raslam::registration::IcpOptions documents each one.
  raslam::registration::IcpScanMatcher matcher;
  matcher.setInputTarget(first);

  // 3. Match the source against it, starting from a guess of first_from_second (the pose of the
  //    second robot in the first robot's frame). Odometry would normally supply the guess; here
  //    we pretend we know nothing and start from the identity, "the robot did not move".
  const raslam::registration::MatchResult result = matcher.Match(second, raslam::Pose2());

  // 4. A match can fail (too few points, too few inliers, poor fit). That is an outcome, not an
  //    exception: `accepted` is false, `failure` says why and the pose is just the guess.
  if (!result.accepted) {
    std::printf("4. match rejected: %s\n", result.failure.c_str());
    return 1;
  }
  std::printf("4. match accepted after %d iterations, %.0f%% of points are inliers\n", result.iterations,
              100.0 * result.inlier_fraction);

  // 5. The answer: the motion from the first pose to the second, and how sure ICP is of it. The
  //    covariance is over (x, y, theta); its diagonal gives a standard deviation per axis.
  const raslam::Pose2& motion = result.target_from_source;
  const Eigen::Matrix3d& covariance = result.covariance;
  std::printf("5. first_from_second: x %.4f ± %.4f m, y %.4f ± %.4f m, theta %.3f ± %.3f deg\n", motion.x(),
              std::sqrt(covariance(0, 0)), motion.y(), std::sqrt(covariance(1, 1)), Degrees(motion.theta()),
              Degrees(std::sqrt(covariance(2, 2))));

  // 6. The scans come from a simulator, so the true motion is known ("x y theta" in a text file).
  //    The error is the motion that remains between the estimate and the truth.
  if (truth_path.empty()) return 0;
  std::ifstream truth_file(truth_path);
  double x, y, theta;
  if (!(truth_file >> x >> y >> theta)) {
    std::fprintf(stderr, "cannot read 'x y theta' from %s\n", truth_path.c_str());
    return 1;
  }
  const raslam::Pose2 truth(x, y, theta);
  const raslam::Pose2 error = raslam::Between(truth, motion);
  std::printf("6. true motion:       x %.4f m, y %.4f m, theta %.3f deg\n", truth.x(), truth.y(),
              Degrees(truth.theta()));
  std::printf("   error: %.4f m, %.3f deg\n", error.translation().norm(), Degrees(std::abs(error.theta())));
  return 0;
} catch (const std::exception& e) {
  // Unreadable files throw raslam::InputError, whose message names the file.
  std::fprintf(stderr, "error: %s\n", e.what());
  return 1;
}
