// Example 05: a CARMEN log as a directory of PCD scans.
//
// Many tools record a laser as one point cloud per scan. raslam reads such a directory with
// io::PcdDirectoryReader; this walkthrough writes one from a CARMEN log, in exactly the format
// the reader takes, so the two inputs can be compared (example 06 maps the directory):
//
//   OUT_DIR/<time>.pcd   one scan each, its returns as points in the laser frame (z = 0); the
//                        file name is the scan's time, the log's ipc_timestamp text unchanged
//   OUT_DIR/odometry.tum the wheel odometry of the laser at every scan time, in time order
//
// No times.txt is needed: the names are the times.
//
//   raslam_example_05_carmen_to_pcd LOG OUT_DIR [--max-scans N] [--no-odometry]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <set>
#include <string>

#include <raslam/raslam.hpp>

namespace fs = std::filesystem;

namespace {

struct Arguments {
  std::string log_path;
  std::string out_dir;
  std::size_t max_scans = static_cast<std::size_t>(-1);
  bool use_odometry = true;
};

// False on a usage error: a missing LOG or OUT_DIR, or an extra argument.
bool ParseArguments(int argc, char** argv, Arguments* arguments) {
  for (int i = 1; i < argc; ++i) {
    const std::string argument = argv[i];
    if (argument == "--max-scans" && i + 1 < argc) {
      arguments->max_scans = std::stoul(argv[++i]);
    } else if (argument == "--no-odometry") {
      arguments->use_odometry = false;
    } else if (arguments->log_path.empty()) {
      arguments->log_path = argument;
    } else if (arguments->out_dir.empty()) {
      arguments->out_dir = argument;
    } else {
      return false;
    }
  }
  return !arguments->log_path.empty() && !arguments->out_dir.empty();
}

// Creates `out_dir` if need be; false, after saying why, when it already holds a scan or a
// times.txt.
bool PrepareOutputDirectory(const std::string& out_dir) {
  fs::create_directories(out_dir);
  for (const auto& entry : fs::directory_iterator(out_dir)) {
    if (entry.path().extension() == ".pcd" || entry.path().filename() == "times.txt") {
      std::fprintf(stderr, "error: %s already holds %s\n", out_dir.c_str(), entry.path().filename().c_str());
      return false;
    }
  }
  return true;
}

// The returns of `scan` as points in the laser frame, in beam order; see step 3.
raslam::io::Points2f ReturnsAsPoints(const raslam::LaserScan& scan) {
  raslam::io::Points2f points;
  for (std::size_t i = 0; i < scan.ranges_meters.size(); ++i) {
    const double range = scan.ranges_meters[i];
    if (!(range > 0.0 && range < scan.no_return_range_meters)) continue;
    const double angle = scan.angle_min_radians + static_cast<double>(i) * scan.angle_increment_radians;
    points.emplace_back(static_cast<float>(range * std::cos(angle)), static_cast<float>(range * std::sin(angle)));
  }
  return points;
}

}  // namespace

int main(int argc, char** argv) try {
  Arguments arguments;
  if (!ParseArguments(argc, argv, &arguments)) {
    std::fprintf(stderr, "usage: %s LOG OUT_DIR [--max-scans N] [--no-odometry]\n", argv[0]);
    return 2;
  }
  const std::string& log_path = arguments.log_path;
  const std::string& out_dir = arguments.out_dir;

  // 1. The output directory must not hold scans already: the reader takes every *.pcd in it,
  //    so scans of two logs would silently mix.
  if (!PrepareOutputDirectory(out_dir)) return 1;

  // 2. Read the log frame by frame (example 02 says what a frame holds).
  raslam::io::CarmenReaderOptions reader_options;
  reader_options.use_odometry = arguments.use_odometry;
  raslam::io::CarmenReader reader(log_path, reader_options);
  raslam::Frame frame;
  raslam::Trajectory odometry;
  std::set<std::string> names;
  std::size_t scans = 0, points_written = 0;
  while (scans < arguments.max_scans && reader.Next(frame)) {
    // 3. A scan's returns become points in the laser frame. A beam that saw nothing (at or
    //    beyond the scan's no-return range) and a failed reading (range 0) give no point: the
    //    reader bins the points back into beams, and a beam without a point is a no-return.
    const raslam::io::Points2f points = ReturnsAsPoints(frame.scan);

    // 4. The file is named by the scan's time text, so trajectories written from the directory
    //    carry the log's own stamps and match its relations files. Two scans with one stamp
    //    would need one file name: that log needs a times.txt instead.
    if (!names.insert(frame.timestamp).second) {
      std::fprintf(stderr, "error: %s: two scans stamped %s\n", log_path.c_str(), frame.timestamp.c_str());
      return 1;
    }
    raslam::io::WritePcdScan(out_dir + "/" + frame.timestamp + ".pcd", points);
    points_written += points.size();
    ++scans;

    // 5. The directory's frames have the laser as the robot (robot_from_laser is the identity),
    //    so the odometry written is that of the laser: odom_from_robot · robot_from_laser.
    //    A failed (NaN) reading is left out; the reader interpolates across it.
    if (frame.odom_from_robot && frame.odom_from_robot->vector().allFinite()) {
      odometry.push_back({frame.timestamp, frame.time_seconds, *frame.odom_from_robot * frame.robot_from_laser});
    }
  }

  // 6. The reader wants odometry in time order and takes the scans in time order too. Some logs
  //    stamp a scan a little before the one preceding it (Intel); sorting keeps each scan with
  //    its own odometry.
  std::stable_sort(odometry.begin(), odometry.end(), [](const raslam::StampedPose& a, const raslam::StampedPose& b) {
    return a.time_seconds < b.time_seconds;
  });
  if (!odometry.empty()) raslam::io::WriteTum(out_dir + "/odometry.tum", odometry);
  std::printf("%zu scans (%zu points) and %zu odometry poses -> %s\n", scans, points_written, odometry.size(),
              out_dir.c_str());
  return scans > 0 ? 0 : 1;
} catch (const std::exception& e) {
  std::fprintf(stderr, "error: %s\n", e.what());
  return 1;
}
