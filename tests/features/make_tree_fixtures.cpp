// Writes the fixtures of features_test under tests/data/features: simulated scans of small worlds
// as PCD files, one pcl::PointXYZ per beam in beam order (laser frame, the laser at the origin
// looking along +x), NaN for a beam that saw nothing; each scene at 180 beams of 1° and 361 beams
// of 0.5° from -90°, with 1 cm Gaussian range noise and a fixed seed per file. trunks.txt
// lists the true trunks. Run by hand when a scene changes:
//   build/tests/make_tree_fixtures tests/data/features
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <pcl/io/pcd_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "raslam/sim/world.hpp"

namespace {

using raslam::sim::Pillar;
using raslam::sim::World;

constexpr double kRangeNoiseMeters = 0.01;
constexpr double kMaxRangeMeters = 30.0;

Eigen::Vector2d Polar(double range, double bearing_degrees) {
  const double bearing = bearing_degrees * M_PI / 180.0;
  return {range * std::cos(bearing), range * std::sin(bearing)};
}

void AddWall(World& world, double x0, double y0, double x1, double y1) { world.walls.push_back({{x0, y0}, {x1, y1}}); }

// Three trunks among walls: a 0.2 m trunk at 5 m, a thin one near by and a thick one far off.
World Trunks() {
  World world;
  world.pillars.push_back({Polar(5.0, 15.0), 0.2});
  world.pillars.push_back({Polar(3.0, -30.0), 0.12});
  world.pillars.push_back({Polar(8.0, -5.0), 0.35});
  AddWall(world, 12, -8, 12, 8);
  AddWall(world, -1, 8, 12, 8);
  AddWall(world, -1, -8, 12, -8);
  return world;
}

// A flat wall 3 m ahead, and in front of it two free-standing boards narrow enough to pass the
// width gate: one facing the laser, one turned by 35°.
World FlatWallAndBoards() {
  World world;
  AddWall(world, 3, -6, 3, 6);
  AddWall(world, -1, 6, 3, 6);
  AddWall(world, -1, -6, 3, -6);
  AddWall(world, 2.0, 1.0, 2.0, 1.6);
  const Eigen::Vector2d middle(2.2, -1.2);
  const Eigen::Vector2d half = 0.25 * Eigen::Vector2d(std::sin(35.0 * M_PI / 180.0), std::cos(35.0 * M_PI / 180.0));
  world.walls.push_back({middle - half, middle + half});
  return world;
}

// The inside corners of a room 4 m deep, and a 0.6 m square box in front of its far wall,
// turned so that one corner points at the laser.
World Corners() {
  World world;
  AddWall(world, 4, -3, 4, 3);
  AddWall(world, -1, 3, 4, 3);
  AddWall(world, -1, -3, 4, -3);
  const Eigen::Vector2d center(2.5, -1.0);
  const Eigen::Vector2d toward_laser = -center.normalized();
  const double half_diagonal = 0.3 * std::sqrt(2.0);
  std::vector<Eigen::Vector2d> corners;
  for (int k = 0; k < 4; ++k) {
    const double angle = std::atan2(toward_laser.y(), toward_laser.x()) + k * M_PI / 2.0;
    corners.push_back(center + half_diagonal * Eigen::Vector2d(std::cos(angle), std::sin(angle)));
  }
  for (int k = 0; k < 4; ++k) world.walls.push_back({corners[k], corners[(k + 1) % 4]});
  return world;
}

// A doorway 0.9 m wide in a 0.15 m thick wall 4 m ahead; the next room's wall is 1 m behind it.
World Doorway() {
  World world;
  const double front = 4.0, back = 4.15, door_low = 0.05, door_high = 0.95;
  AddWall(world, front, -6, front, door_low);
  AddWall(world, front, door_low, back, door_low);
  AddWall(world, back, door_low, back, -6);
  AddWall(world, front, 6, front, door_high);
  AddWall(world, front, door_high, back, door_high);
  AddWall(world, back, door_high, back, 6);
  AddWall(world, 5.15, -6, 5.15, 6);
  AddWall(world, -1, 6, 5.15, 6);
  AddWall(world, -1, -6, 5.15, -6);
  return world;
}

// Wall pieces of `step_degrees` along the circle (center, radius) from angle `from_degrees` to
// `to_degrees`.
void AddArc(World& world, const Eigen::Vector2d& center, double radius, double from_degrees, double to_degrees,
            double step_degrees) {
  const int pieces = static_cast<int>(std::lround((to_degrees - from_degrees) / step_degrees));
  for (int k = 0; k < pieces; ++k) {
    const double a0 = (from_degrees + k * step_degrees) * M_PI / 180.0;
    const double a1 = (from_degrees + (k + 1) * step_degrees) * M_PI / 180.0;
    world.walls.push_back({center + radius * Eigen::Vector2d(std::cos(a0), std::sin(a0)),
                           center + radius * Eigen::Vector2d(std::cos(a1), std::sin(a1))});
  }
}

// A concave shell: 140° of a circle of radius 0.4 m, 3 m away, open towards the laser (the
// inside of an arched niche); a wall 8 m ahead behind it.
World ConcaveShell() {
  World world;
  AddArc(world, Polar(3.0, 10.0), 0.4, 10.0 - 70.0, 10.0 + 70.0, 5.0);
  AddWall(world, 8, -10, 8, 10);
  return world;
}

// Inside a round room of radius 2.5 m, the laser 0.8 m off its centre.
World RoundRoom() {
  World world;
  AddArc(world, {0.8, 0.3}, 2.5, 0.0, 360.0, 2.0);
  return world;
}

pcl::PointCloud<pcl::PointXYZ> Scan(const World& world, int beams, double increment_degrees, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, kRangeNoiseMeters);
  const double increment = increment_degrees * M_PI / 180.0;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  pcl::PointCloud<pcl::PointXYZ> cloud;
  for (int i = 0; i < beams; ++i) {
    const double angle = -M_PI / 2.0 + i * increment;
    const auto range = world.CastRay(Eigen::Vector2d::Zero(), angle, kMaxRangeMeters);
    if (!range) {
      cloud.push_back(pcl::PointXYZ(nan, nan, nan));
      continue;
    }
    const double r = *range + noise(rng);
    cloud.push_back(
        pcl::PointXYZ(static_cast<float>(r * std::cos(angle)), static_cast<float>(r * std::sin(angle)), 0.0f));
  }
  cloud.is_dense = false;
  return cloud;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_tree_fixtures OUT_DIR\n");
    return 2;
  }
  const std::string dir = argv[1];
  struct Scene {
    const char* name;
    World world;
  };
  const std::vector<Scene> scenes = {
      {"trunks", Trunks()},   {"wall", FlatWallAndBoards()},     {"corner", Corners()},
      {"doorway", Doorway()}, {"concave_shell", ConcaveShell()}, {"round_room", RoundRoom()}};
  std::string truth = "# fixture center_x_meters center_y_meters radius_meters (laser frame)\n";
  std::uint32_t seed = 1;
  for (const Scene& scene : scenes) {
    for (const int beams : {180, 361}) {
      const double increment_degrees = beams == 180 ? 1.0 : 0.5;
      const std::string name = std::string(scene.name) + "_" + std::to_string(beams);
      const std::string path = dir + "/" + name + ".pcd";
      const auto cloud = Scan(scene.world, beams, increment_degrees, seed++);
      bool written = false;
      try {  // PCL throws pcl::IOException, or returns < 0, when it cannot write
        written = pcl::io::savePCDFileBinary(path, cloud) >= 0;
      } catch (const std::exception&) {
      }
      if (!written) {
        std::fprintf(stderr, "cannot write %s\n", path.c_str());
        return 1;
      }
      for (const Pillar& pillar : scene.world.pillars) {
        char line[128];
        std::snprintf(line, sizeof line, "%s %.6f %.6f %.6f\n", name.c_str(), pillar.center.x(), pillar.center.y(),
                      pillar.radius_meters);
        truth += line;
      }
    }
  }
  std::FILE* file = std::fopen((dir + "/trunks.txt").c_str(), "w");
  if (file == nullptr || std::fputs(truth.c_str(), file) < 0 || std::fclose(file) != 0) {
    std::fprintf(stderr, "cannot write %s/trunks.txt\n", dir.c_str());
    return 1;
  }
  return 0;
}
