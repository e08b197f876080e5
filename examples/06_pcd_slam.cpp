// Example 06: SLAM on a directory of PCD scans.
//
// Example 02 mapped a CARMEN log. Here the input is what many recorders write instead: one
// point cloud per scan, named by its time, with the odometry beside it (the format of
// raslam::io::PcdDirectoryReader; example 05 writes one from a CARMEN log). The pipeline is the
// same; only the frame source changes.
//
//   raslam_example_06_pcd_slam PCD_DIR OUT_DIR [--mode icp|icp+grid|raslam|raslam+lc] [--no-odometry]
//
// Writes OUT_DIR/trajectory.tum and prints a summary.
#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>

#include <raslam/raslam.hpp>

int main(int argc, char** argv) try {
  std::string pcd_dir, out_dir, mode = "raslam";
  bool use_odometry = true;
  bool usage_error = false;
  for (int i = 1; i < argc; ++i) {
    const std::string argument = argv[i];
    if (argument == "--mode" && i + 1 < argc) {
      mode = argv[++i];
    } else if (argument == "--no-odometry") {
      use_odometry = false;
    } else if (pcd_dir.empty()) {
      pcd_dir = argument;
    } else if (out_dir.empty()) {
      out_dir = argument;
    } else {
      usage_error = true;
    }
  }
  if (usage_error || pcd_dir.empty() || out_dir.empty()) {
    std::fprintf(stderr, "usage: %s PCD_DIR OUT_DIR [--mode icp|icp+grid|raslam|raslam+lc] [--no-odometry]\n", argv[0]);
    return 2;
  }

  // 1. Open the directory. The reader lists the scans and their times (the file names, or a
  //    times.txt) and reads odometry.tum if there is one; each PCD is read when its frame is
  //    asked for. Every cloud is binned into a LaserScan of uniform beams, because the grid casts
  //    rays and the tree extractor cuts segments along beams. Bad input throws raslam::InputError
  //    naming the file and line.
  raslam::io::PcdDirectoryReaderOptions reader_options;
  reader_options.use_odometry = use_odometry;
  raslam::io::PcdDirectoryReader reader(pcd_dir, reader_options);
  std::printf("1. %s: %zu scans, times from %s, %zu odometry poses\n", pcd_dir.c_str(), reader.stats().scans,
              reader.stats().times_from_file ? "times.txt" : "the file names", reader.stats().odometry_samples);

  // 2. Run the pipeline of the chosen mode. `raslam` (the default) matches each scan against
  //    a local submap, fuses the match with the odometry, and corrects the pose against the
  //    occupancy grid and the tree-trunk map with the Gaussian particle filter.
  raslam::pipeline::RunOptions options;
  options.mode = raslam::pipeline::ParseMode(mode);
  const raslam::pipeline::RunSummary summary = raslam::pipeline::Run(reader, options);

  // 3. The trajectory: the laser's pose in the map for every scan, stamped with the scan's time
  //    text as the directory wrote it.
  std::filesystem::create_directories(out_dir);
  const std::string trajectory_path = out_dir + "/trajectory.tum";
  raslam::io::WriteTum(trajectory_path, summary.laser_trajectory);

  // 4. What happened.
  double path_meters = 0.0;
  for (std::size_t i = 1; i < summary.laser_trajectory.size(); ++i) {
    path_meters +=
        (summary.laser_trajectory[i].pose.translation() - summary.laser_trajectory[i - 1].pose.translation()).norm();
  }
  const raslam::io::PcdDirectoryStats& stats = reader.stats();
  std::printf(
      "4. mode %s: %zu scans (%zu with odometry, %zu outside the odometry's span), "
      "%zu failed matches\n",
      raslam::pipeline::ToString(options.mode).c_str(), summary.frames, summary.frames_with_odometry,
      stats.frames_outside_odometry, summary.failed_matches);
  std::printf("   %zu points binned into beams, %zu behind a nearer point of their beam\n", stats.points,
              stats.points_behind_nearer);
  if (summary.features) {
    std::printf("   %zu confirmed landmarks (tree trunks, pillars)\n", summary.features->confirmed_count());
  }
  const double real_time_factor = summary.real_time_factor();
  std::printf("   path %.3f m over %.1f s of scans, in %.2f s (%.0fx real time)\n", path_meters,
              summary.log_duration_seconds, summary.wall_seconds, real_time_factor);
  std::printf("   wrote %s (%zu poses)\n", trajectory_path.c_str(), summary.laser_trajectory.size());
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "error: %s\n", e.what());
  return 1;
}
