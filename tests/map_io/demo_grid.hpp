#pragma once

// The map_io tests' small known world: grids filled from the simulated demo building.

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "raslam/core/frame.hpp"
#include "raslam/core/pose2.hpp"
#include "raslam/grid/occupancy_grid.hpp"
#include "raslam/sim/simulator.hpp"
#include "raslam/sim/world.hpp"

namespace raslam::map_io::testing {

// The first `frames` scans of the demo run inserted at their true poses; returns the poses.
inline std::vector<Pose2> DemoGrid(grid::OccupancyGrid& grid, int frames) {
  sim::Simulator simulator(sim::MakeDemoWorld(), sim::MakeDemoPath());
  std::vector<Pose2> poses;
  Frame frame;
  for (int i = 0; i < frames && simulator.Next(frame); ++i) {
    poses.push_back(simulator.ground_truth().back().pose);
    grid.InsertScan(frame.scan, poses.back() * frame.robot_from_laser);
  }
  return poses;
}

inline std::vector<std::string> FilesIn(const std::string& dir) {
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(dir)) {
    if (entry.is_regular_file()) {
      names.push_back(std::filesystem::relative(entry.path(), dir).generic_string());
    }
  }
  std::sort(names.begin(), names.end());
  return names;
}

}  // namespace raslam::map_io::testing
