// Example 02: SLAM on a recorded log, and how good the result is.
//
// Example 01 matched one pair of scans. A run does that for every scan of a log: each new scan is
// matched against a local map of the recent ones, fused with wheel odometry when the log has it,
// and the poses chain into a trajectory. This walkthrough runs the default pipeline on a CARMEN
// log, writes the trajectory, and scores it against ground-truth relations if you have them.
//
//   raslam_example_02_run_log LOG TRAJECTORY_OUT.tum [RELATIONS]
//
// e.g. with the ACES log of the shared data folder:
//   raslam_example_02_run_log ../shared/data/aces/aces.clf.gz aces.tum ../shared/data/aces/aces.relations
#include <cmath>
#include <cstdio>
#include <exception>
#include <string>

#include <raslam/raslam.hpp>

int main(int argc, char** argv) try {
  if (argc < 3 || argc > 4) {
    std::fprintf(stderr, "usage: %s LOG TRAJECTORY_OUT.tum [RELATIONS]\n", argv[0]);
    return 2;
  }
  const std::string log_path = argv[1];
  const std::string trajectory_path = argv[2];

  // 1. Open the log. The reader streams it (plain text or gzip) one laser message at a time and
  //    turns each into a raslam::Frame: the ranges, the laser mounting and, if the log has it,
  //    the wheel odometry. Malformed lines throw raslam::InputError naming the file and line.
  raslam::io::CarmenReader reader(log_path);

  // 2. Run the pipeline. Default RunOptions give the `icp` mode, preprocessing, odometry noise,
  //    scan matching and the local submap with the defaults written in their option structs;
  //    `raslam config --defaults` prints them all. Run reads the source to its end.
  const raslam::pipeline::RunOptions options;
  const raslam::pipeline::RunSummary summary = raslam::pipeline::Run(reader, options);

  // 3. What happened: how many scans, how many could not be matched (the prediction stood in
  //    for them), and how fast compared with the time the log covers.
  std::printf("3. %zu scans (%zu with odometry), %zu failed matches\n", summary.frames, summary.frames_with_odometry,
              summary.failed_matches);
  const double real_time_factor = summary.real_time_factor();
  std::printf("   %.1f s of log in %.2f s: %.0fx real time\n", summary.log_duration_seconds, summary.wall_seconds,
              real_time_factor);

  // 4. The trajectory holds the laser's pose in the map frame for every scan, stamped with the
  //    log's own timestamp text. TUM format: `timestamp x y z qx qy qz qw` per line.
  raslam::io::WriteTum(trajectory_path, summary.laser_trajectory);
  std::printf("4. wrote %s (%zu poses)\n", trajectory_path.c_str(), summary.laser_trajectory.size());

  // 5. A log has no absolute ground truth, but Kümmerle et al. (2009) publish relations: for
  //    pairs of timestamps, the true motion between the two poses. The metric compares each with
  //    the same motion in our trajectory. Being relative, it does not count an early error again
  //    at every later pose. Poses are matched to relations by exact timestamp text.
  if (argc < 4) return 0;
  const auto relations = raslam::io::ReadRelations(argv[3]);
  const raslam::eval::RelationErrors errors = raslam::eval::EvaluateRelations(relations, summary.laser_trajectory);
  std::printf("5. %zu relations used, %zu missing\n", errors.relations_used, errors.relations_missing);
  std::printf("   translation error %.4f ± %.4f m, rotation error %.3f ± %.3f deg\n", errors.translation_meters.mean,
              errors.translation_meters.stddev, errors.rotation_radians.mean * 180.0 / M_PI,
              errors.rotation_radians.stddev * 180.0 / M_PI);
  return errors.relations_used > 0 ? 0 : 1;
} catch (const std::exception& e) {
  std::fprintf(stderr, "error: %s\n", e.what());
  return 1;
}
