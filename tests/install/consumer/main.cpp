// Uses an installed raslam: the umbrella header, Pose2 algebra and one ICP match on two small
// synthetic clouds. Exits 0 when everything behaves, 1 with a message otherwise.
#include <cmath>
#include <cstdio>
#include <memory>

#include <raslam/raslam.hpp>

namespace {

using Cloud = raslam::registration::IcpScanMatcher::Cloud;

bool Near(const raslam::Pose2& a, const raslam::Pose2& b, double meters, double radians) {
  return (a.translation() - b.translation()).norm() <= meters &&
         std::abs(raslam::NormalizeAngle(a.theta() - b.theta())) <= radians;
}

// The walls of a 6 m x 4 m room with a pillar, every 2 cm, seen from `room_from_robot`.
Cloud::Ptr Room(const raslam::Pose2& room_from_robot) {
  const raslam::Pose2 robot_from_room = room_from_robot.inverse();
  auto cloud = std::make_shared<Cloud>();
  auto add = [&](double x, double y) {
    const Eigen::Vector2d p = robot_from_room * Eigen::Vector2d(x, y);
    cloud->points.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()), 0.0f);
  };
  for (double s = 0.0; s < 6.0; s += 0.02) add(s - 3.0, -2.0), add(s - 3.0, 2.0);
  for (double s = 0.0; s < 4.0; s += 0.02) add(-3.0, s - 2.0), add(3.0, s - 2.0);
  for (double s = 0.0; s < 0.5; s += 0.02) add(1.0 + s, 0.5), add(1.0, 0.5 + s);
  cloud->width = static_cast<std::uint32_t>(cloud->points.size());
  cloud->height = 1;
  return cloud;
}

}  // namespace

int main() {
  const raslam::Pose2 a(1.0, 2.0, 0.5), b(-0.3, 0.4, -1.2);
  if (!Near(a.inverse() * (a * b), b, 1e-12, 1e-12)) {
    std::fprintf(stderr, "consumer: Pose2 compose/inverse round trip failed\n");
    return 1;
  }

  const raslam::Pose2 first_from_second(0.2, -0.1, 0.05);
  raslam::registration::IcpScanMatcher matcher;
  matcher.setInputTarget(Room(raslam::Pose2()));
  const raslam::registration::MatchResult result = matcher.Match(Room(first_from_second), raslam::Pose2());
  if (!result.accepted || !Near(result.target_from_source, first_from_second, 0.01, 0.005)) {
    std::fprintf(stderr, "consumer: ICP gave (%.4f, %.4f, %.4f), accepted %d (%s); expected (%.4f, %.4f, %.4f)\n",
                 result.target_from_source.x(), result.target_from_source.y(), result.target_from_source.theta(),
                 result.accepted, result.failure.c_str(), first_from_second.x(), first_from_second.y(),
                 first_from_second.theta());
    return 1;
  }
  std::printf("consumer: raslam found, Pose2 and IcpScanMatcher work\n");
  return 0;
}
