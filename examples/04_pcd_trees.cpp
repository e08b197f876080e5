// Example 04: tree trunks from a PCD scan, in a PCL program.
//
// raslam's tree extractor is a PCL-style component: give it a pcl::PointCloud<pcl::PointXYZ>
// with setInputCloud(), call compute(), get the trunks. This walkthrough loads one laser scan
// with PCL's own reader, finds the trunks in it, and writes them out twice: as CSV (centre,
// radius, range, bearing, standard deviations) and as a PCD of the trunk centres, for a viewer
// or the next PCL stage.
//
//   raslam_example_04_pcd_trees SCAN.pcd [TREES.csv|- [CENTRES.pcd]]
//
// The CSV goes to TREES.csv, or to stdout when it is omitted or "-"; the messages go to stderr.
#include <cmath>
#include <cstdio>
#include <exception>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <pcl/io/pcd_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <raslam/raslam.hpp>

int main(int argc, char** argv) try {
  if (argc < 2 || argc > 4) {
    std::fprintf(stderr, "usage: %s SCAN.pcd [TREES.csv|- [CENTRES.pcd]]\n", argv[0]);
    return 2;
  }
  const std::string scan_path = argv[1];
  const std::string csv_path = argc > 2 ? argv[2] : "-";
  const std::string centres_path = argc > 3 ? argv[3] : "";

  // 1. Load the scan as PCL does. The extractor expects one planar scan in the laser frame
  //    (x forward, y left, metres; z is ignored) with its points in beam order, as a laser
  //    driver writes them. A point of NaNs (a beam that saw nothing, in a cloud of one point
  //    per beam) breaks a segment, and so does a jump in bearing of more than about 3 degrees.
  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  if (pcl::io::loadPCDFile(scan_path, *cloud) < 0) {
    std::fprintf(stderr, "error: %s: cannot read it as a PCD file\n", scan_path.c_str());
    return 1;
  }
  std::fprintf(stderr, "1. %s: %zu points\n", scan_path.c_str(), cloud->size());

  // 2. Find the trunks. The extractor cuts the scan into segments at range jumps, fits a circle
  //    to each segment that could be a trunk (PCL's SampleConsensusModelCircle2D, then least
  //    squares) and keeps the circles that look like a trunk seen from the laser. The default
  //    options suit a SICK-class laser in a park; raslam::features::TreeExtractorOptions says
  //    what each one does.
  raslam::features::TreeExtractor extractor;
  extractor.setInputCloud(cloud);
  std::vector<raslam::FeatureObservation> trees;
  extractor.compute(trees);

  // 3. Why the other segments were not trunks: segments() holds a verdict for each one, which
  //    is where to look when a trunk you can see in the cloud is missing.
  std::map<std::string, int> verdicts;
  for (const auto& segment : extractor.segments()) ++verdicts[raslam::features::ToString(segment.verdict)];
  std::fprintf(stderr, "3. %zu segments:", extractor.segments().size());
  for (const auto& [verdict, count] : verdicts) std::fprintf(stderr, " %s %d", verdict.c_str(), count);
  std::fprintf(stderr, "\n");

  // 4. The trunks as CSV. Each has a centre and a radius in the frame of the cloud, the range and
  //    bearing of the centre from the laser, and a covariance of the centre from the range and
  //    bearing noise of its points: its square roots along x and y are the standard deviations.
  std::FILE* csv = csv_path == "-" ? stdout : std::fopen(csv_path.c_str(), "w");
  if (csv == nullptr) {
    std::fprintf(stderr, "error: %s: cannot write\n", csv_path.c_str());
    return 1;
  }
  std::fprintf(csv, "x,y,radius,range,bearing,sigma_x,sigma_y\n");
  for (const auto& tree : trees) {
    std::fprintf(csv, "%.4f,%.4f,%.4f,%.4f,%.5f,%.4f,%.4f\n", tree.center_robot.x(), tree.center_robot.y(),
                 tree.radius_meters, tree.range_meters, tree.bearing_radians, std::sqrt(tree.covariance(0, 0)),
                 std::sqrt(tree.covariance(1, 1)));
  }
  if (csv != stdout && std::fclose(csv) != 0) {
    std::fprintf(stderr, "error: %s: cannot write\n", csv_path.c_str());
    return 1;
  }
  std::fprintf(stderr, "4. %zu trunks -> %s\n", trees.size(), csv_path == "-" ? "standard output" : csv_path.c_str());

  // 5. The trunk centres as a cloud, at z = 0. raslam's writer is used because it also writes a
  //    cloud without points (a scan without trunks), which PCL's savePCDFileBinary refuses.
  if (!centres_path.empty()) {
    raslam::io::Points2f centres;
    for (const auto& tree : trees) centres.push_back(tree.center_robot.cast<float>());
    raslam::io::WritePcdScan(centres_path, centres);
    std::fprintf(stderr, "5. trunk centres -> %s\n", centres_path.c_str());
  }
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "error: %s\n", e.what());
  return 1;
}
