// The snippet of docs/library.md's "Using the pieces from a PCL program", compiled and run. This
// target links raslam::features and raslam::registration (and the simulator, for the scans) but
// not the rest of raslam. DocSnippetIsInThisFile keeps docs/library.md and this file the same.
#include <raslam/features/tree_extractor.hpp>
#include <raslam/registration/icp_scan_matcher.hpp>

#include <algorithm>
#include <cmath>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "raslam/sim/simulator.hpp"
#include "raslam/sim/world.hpp"
#include "test_support.hpp"

namespace {

struct SnippetResult {
  std::vector<raslam::FeatureObservation> trunks;
  raslam::Pose2 previous_from_current;
  bool accepted = false;
};

// docs/library.md's lines, between the includes above and the return.
SnippetResult RunSnippet(const pcl::PointCloud<pcl::PointXYZ>::Ptr& previous,
                         const pcl::PointCloud<pcl::PointXYZ>::Ptr& current) {
  // The lines are docs/library.md's, aligned as there.
  // clang-format off
  raslam::features::TreeExtractor extractor;          // TreeExtractorOptions{}: the defaults
  extractor.setInputCloud(current);                   // one scan: laser frame, beam order
  std::vector<raslam::FeatureObservation> trunks;     // centre, radius, covariance
  extractor.compute(trunks);

  raslam::registration::IcpScanMatcher matcher;       // IcpOptions{}: the defaults
  matcher.setInputTarget(previous);
  const raslam::registration::MatchResult match = matcher.Match(current, raslam::Pose2());
  raslam::Pose2 previous_from_current;                // the identity when the match fails
  if (match.accepted) previous_from_current = match.target_from_source;  // + match.covariance
  // clang-format on
  return {trunks, previous_from_current, match.accepted};
}

// The returns of a simulated scan, in beam order, at z = 0.
pcl::PointCloud<pcl::PointXYZ>::Ptr ToCloud(const raslam::LaserScan& scan) {
  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  for (std::size_t i = 0; i < scan.ranges_meters.size(); ++i) {
    const double range = scan.ranges_meters[i];
    if (!(range > 0.0 && range < scan.no_return_range_meters)) continue;
    const double angle = scan.angle_min_radians + i * scan.angle_increment_radians;
    cloud->push_back(
        pcl::PointXYZ(static_cast<float>(range * std::cos(angle)), static_cast<float>(range * std::sin(angle)), 0.0f));
  }
  return cloud;
}

std::vector<std::string> TrimmedLines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream stream(text);
  for (std::string line; std::getline(stream, line);) {
    const auto begin = line.find_first_not_of(" \t");
    const auto end = line.find_last_not_of(" \t\r");
    lines.push_back(begin == std::string::npos ? "" : line.substr(begin, end - begin + 1));
  }
  return lines;
}

TEST(PclProgram, DocSnippetFindsTrunksAndTheMotion) {
  // Two consecutive scans of the simulated park, 0.12 m apart.
  raslam::sim::Simulator simulator(raslam::sim::MakeParkWorld(), raslam::sim::MakeParkPath());
  raslam::Frame first, second;
  ASSERT_TRUE(simulator.Next(first));
  ASSERT_TRUE(simulator.Next(second));
  const raslam::Pose2 truth = raslam::Between(simulator.ground_truth()[0].pose, simulator.ground_truth()[1].pose);

  const SnippetResult result = RunSnippet(ToCloud(first.scan), ToCloud(second.scan));
  EXPECT_GE(result.trunks.size(), 3u);
  ASSERT_TRUE(result.accepted);
  EXPECT_TRUE(raslam::testing::PosesNear(truth, result.previous_from_current, 0.02, 0.005));
}

TEST(PclProgram, DocSnippetIsInThisFile) {
  // Every line of docs/library.md's C++ block under the section's heading is a line of this file,
  // in the same order.
  const std::vector<std::string> doc = TrimmedLines(raslam::testing::ReadText(RASLAM_LIBRARY_DOC));
  const std::vector<std::string> source = TrimmedLines(raslam::testing::ReadText(RASLAM_THIS_FILE));
  auto line = std::find(doc.begin(), doc.end(), "## Using the pieces from a PCL program");
  ASSERT_NE(line, doc.end()) << "no section 'Using the pieces from a PCL program' in " << RASLAM_LIBRARY_DOC;
  line = std::find(line, doc.end(), "```cpp");
  ASSERT_NE(line, doc.end()) << "no C++ block in the section";
  auto position = source.begin();
  std::size_t checked = 0;
  for (++line; line != doc.end() && *line != "```"; ++line) {
    if (line->empty()) continue;
    const auto found = std::find(position, source.end(), *line);
    ASSERT_NE(found, source.end()) << RASLAM_LIBRARY_DOC << " line not in " << RASLAM_THIS_FILE
                                   << " (in order): " << *line;
    position = found + 1;
    ++checked;
  }
  EXPECT_GE(checked, 10u);
}

}  // namespace
