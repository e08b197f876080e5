// Writes the registration fixtures under tests/data/registration: two simulated scans of the demo
// world at known poses as PCD files, and the true motion between them. Run by hand when the
// simulator changes:  build/tests/make_registration_fixtures tests/data/registration
#include <cstdio>
#include <string>

#include "raslam/io/atomic_file.hpp"
#include "raslam/io/pcd_scan.hpp"
#include "raslam/sim/simulator.hpp"

namespace {

raslam::io::Points2f Scan(const raslam::sim::World& world, const raslam::Pose2& pose, std::mt19937& rng) {
  std::normal_distribution<double> noise(0.0, 0.01);
  raslam::io::Points2f points;
  for (int i = 0; i < 180; ++i) {
    const double angle = -M_PI / 2.0 + i * M_PI / 180.0;
    const auto range = world.CastRay(pose.translation(), pose.theta() + angle, 30.0);
    if (!range) continue;
    const double r = *range + noise(rng);
    points.emplace_back(static_cast<float>(r * std::cos(angle)), static_cast<float>(r * std::sin(angle)));
  }
  return points;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_registration_fixtures OUT_DIR\n");
    return 2;
  }
  const std::string dir = argv[1];
  const raslam::sim::World world = raslam::sim::MakeDemoWorld();
  const auto path = raslam::sim::MakeDemoPath();
  std::mt19937 rng(3);
  // Two poses on the demo path, the second 0.3 m on and turned by 0.1 rad.
  const Eigen::Vector2d start = path[0], next = path[1];
  const double heading = std::atan2(next.y() - start.y(), next.x() - start.x());
  const raslam::Pose2 map_from_first(start.x(), start.y(), heading);
  const raslam::Pose2 first_from_second(0.3, 0.05, 0.1);
  const raslam::Pose2 map_from_second = map_from_first * first_from_second;
  raslam::io::WritePcdScan(dir + "/scan_first.pcd", Scan(world, map_from_first, rng));
  raslam::io::WritePcdScan(dir + "/scan_second.pcd", Scan(world, map_from_second, rng));
  char text[128];
  std::snprintf(text, sizeof text, "%.9f %.9f %.9f\n", first_from_second.x(), first_from_second.y(),
                first_from_second.theta());
  raslam::io::WriteFileAtomically(dir + "/first_from_second.txt", text);
  return 0;
}
