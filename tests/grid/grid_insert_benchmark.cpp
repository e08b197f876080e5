// Times OccupancyGrid::InsertScan and ScanLogLikelihood per scan: on the whole demo simulator run
// and on the real ACES logs (raw log at odometry poses, and Stachniss' corrected log). Not a test.
//
//   grid_insert_benchmark [output_folder]
//
// With an output folder it also writes the maps there (PNG, PGM/YAML, .bt) for a look.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "raslam/grid/occupancy_grid.hpp"
#include "raslam/io/carmen_reader.hpp"
#include "raslam/map_io/map_png.hpp"
#include "raslam/map_io/map_server.hpp"
#include "raslam/map_io/octomap_bt.hpp"
#include "raslam/sim/simulator.hpp"
#include "test_support.hpp"

namespace {

using Clock = std::chrono::steady_clock;
using raslam::Frame;
using raslam::Pose2;
using raslam::grid::OccupancyGrid;

struct Timing {
  std::vector<double> insert_ms;
  std::vector<double> likelihood_us;
  std::vector<Pose2> trajectory;
  int growths = 0;
};

void Print(const char* name, const OccupancyGrid& grid, Timing& t) {
  auto stats = [](std::vector<double>& v, double* mean, double* median, double* p99, double* max) {
    std::sort(v.begin(), v.end());
    double sum = 0.0;
    for (double x : v) sum += x;
    *mean = sum / v.size();
    *median = v[v.size() / 2];
    *p99 = v[std::min(v.size() - 1, v.size() * 99 / 100)];
    *max = v.back();
  };
  double mean, median, p99, max;
  stats(t.insert_ms, &mean, &median, &p99, &max);
  std::printf("%-28s %5zu scans  InsertScan ms: mean %.3f median %.3f p99 %.3f max %.3f\n", name, t.insert_ms.size(),
              mean, median, p99, max);
  stats(t.likelihood_us, &mean, &median, &p99, &max);
  std::printf("%-28s              ScanLogLikelihood us: mean %.2f median %.2f max %.2f\n", "", mean, median, max);
  const auto& b = grid.bounds();
  std::printf("%-28s              window %d x %d cells, %zu occupied, %zu tree nodes\n", "", b.width, b.height,
              grid.occupied_cells(), grid.tree().size());
}

// Inserts every frame at `pose_of(frame)`, timing each call.
template <typename PoseOf>
Timing Run(raslam::FrameSource& source, OccupancyGrid& grid, PoseOf pose_of) {
  Timing timing;
  Frame frame;
  while (source.Next(frame)) {
    const Pose2 map_from_robot = pose_of(frame);
    const Pose2 map_from_laser = map_from_robot * frame.robot_from_laser;
    OccupancyGrid::Points points;
    for (std::size_t i = 0; i < frame.scan.ranges_meters.size(); ++i) {
      const float r = frame.scan.ranges_meters[i];
      if (!(r > 0.0f) || r >= frame.scan.no_return_range_meters) continue;
      const double a = frame.scan.angle_min_radians + i * frame.scan.angle_increment_radians;
      const Eigen::Vector2d p = frame.robot_from_laser * Eigen::Vector2d(r * std::cos(a), r * std::sin(a));
      points.push_back(p.cast<float>());
    }
    if (grid.scans_inserted() > 0) {
      const auto start = Clock::now();
      volatile double l = grid.ScanLogLikelihood(points, map_from_robot, 0.1);
      (void)l;
      timing.likelihood_us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - start).count());
    }
    const auto start = Clock::now();
    const raslam::grid::CellBox before = grid.bounds();
    grid.InsertScan(frame.scan, map_from_laser);
    timing.insert_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - start).count());
    const bool grew = grid.bounds().width != before.width || grid.bounds().height != before.height;
    timing.growths += grew ? 1 : 0;
    if (timing.insert_ms.back() > 2.0) {
      std::printf("  slow scan %zu: %.2f ms%s\n", timing.insert_ms.size() - 1, timing.insert_ms.back(),
                  grew ? " (window grew)" : "");
    }
    timing.trajectory.push_back(map_from_robot);
  }
  return timing;
}

void Write(const std::string& folder, const std::string& name, const OccupancyGrid& grid, const Timing& timing) {
  if (folder.empty()) return;
  const auto start = Clock::now();
  raslam::map_io::WritePng(folder + "/" + name + ".png", grid, timing.trajectory);
  raslam::map_io::WritePgmYaml(grid, folder + "/" + name + ".pgm", folder + "/" + name + ".yaml");
  raslam::map_io::WriteBt(grid, folder + "/" + name + ".bt");
  std::printf("%-28s              exports written in %.0f ms\n", "",
              std::chrono::duration<double, std::milli>(Clock::now() - start).count());
}

}  // namespace

int main(int argc, char** argv) {
  const std::string folder = argc > 1 ? argv[1] : "";
  {
    raslam::sim::Simulator simulator(raslam::sim::MakeDemoWorld(), raslam::sim::MakeDemoPath());
    OccupancyGrid grid;
    Timing timing = Run(simulator, grid, [&](const Frame&) { return simulator.ground_truth().back().pose; });
    Print("simulator (demo, truth)", grid, timing);
    Write(folder, "sim", grid, timing);
  }
  const auto data = raslam::testing::DataDir();
  if (!data) {
    std::printf("real data folder absent; skipping ACES\n");
    return 0;
  }
  for (const char* log : {"aces/aces.clf.gz", "aces/aces-corrected.log.gz"}) {
    raslam::io::CarmenReader reader(*data + "/" + log);
    OccupancyGrid grid;
    Timing timing = Run(reader, grid, [](const Frame& frame) { return *frame.odom_from_robot; });
    Print(log, grid, timing);
    Write(folder, std::string(log).find("corrected") != std::string::npos ? "aces_corrected" : "aces_odometry", grid,
          timing);
  }
  return 0;
}
