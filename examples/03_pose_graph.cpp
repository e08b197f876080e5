// Example 03: a pose graph, and how loop closure makes it consistent (Lu & Milios 1997).
//
// A run chains scan-match increments into a trajectory, and their small errors add up: after a
// loop the robot is not where it started. Keep some poses as the nodes of a graph, the increments
// between consecutive ones as edges, and add a loop edge when the robot recognises a place it has
// seen; least squares then spreads the loop's error over all the poses.
//
//   raslam_example_03_pose_graph [GRAPH.g2o[.gz]]
//
// Without an argument it builds a small square loop in code; with one it optimises that g2o file,
// e.g. ../shared/data/posegraphs/MIT.g2o (`raslam optimize` does the same with more options).
#include <cmath>
#include <cstdio>
#include <exception>

#include <raslam/raslam.hpp>

namespace lc = raslam::loop_closure;

int main(int argc, char** argv) try {
  if (argc > 2) {
    std::fprintf(stderr, "usage: %s [GRAPH.g2o]\n", argv[0]);
    return 2;
  }
  lc::PoseGraph graph;
  if (argc == 2) {
    // 1a. Read the graph. Files with VERTEX_SE2 lines give the poses; files with only EDGE_SE2
    //     lines leave them at the origin for the initialisation below. Malformed lines throw
    //     raslam::InputError naming the file and line.
    graph = raslam::map_io::ReadG2o(argv[1]).graph;
  } else {
    // 1b. Build one: five poses around a 2 m square. The odometry says each side is 2 m and each
    //     corner a quarter turn, but it over-turns by 0.1 rad, so chained, the poses do not close.
    //     The information is the inverse covariance of the (dx, dy, dθ) error: 10 cm and 0.1 rad
    //     for the odometry.
    const Eigen::Matrix3d odometry_information = Eigen::Vector3d(100.0, 100.0, 100.0).asDiagonal();
    for (long id = 0; id < 5; ++id) graph.AddVertex(id, raslam::Pose2());
    for (std::size_t i = 0; i < 4; ++i)
      graph.AddEdge(i, i + 1, raslam::Pose2(2.0, 0.0, M_PI / 2 + 0.1), odometry_information);
    // The loop edge: the scan at pose 4 matched the one at pose 0, "you are back where you began".
    graph.AddEdge(0, 4, raslam::Pose2(0.0, 0.0, 0.0), Eigen::Matrix3d::Identity() * 1e4);
  }

  // 2. Initialise. The optimizer finds the minimum nearest its start, and the chained odometry can
  //    be a poor start (its heading drift wraps loop errors past ±π); LAGO solves the orientations,
  //    then the positions, as linear least squares. Pose 0 (graph.fixed_vertex) stays put.
  lc::InitializeChain(graph);
  std::printf("2. chained odometry:  chi2 %.6g\n", lc::ChiSquare(graph));
  lc::InitializeLago(graph);
  std::printf("   LAGO start:        chi2 %.6g\n", lc::ChiSquare(graph));

  // 3. Optimise: Levenberg-Marquardt over all poses but the fixed one. A robust kernel
  //    (options.kernel = kHuber or kCauchy) would limit the pull of a wrong loop edge.
  const lc::OptimizationResult result = lc::Optimize(graph);
  std::printf("3. optimised:         chi2 %.6g after %d iterations (%s, %.3f s)\n", result.final_chi_square,
              result.iterations, result.converged ? "converged" : "not converged", result.seconds);

  // 4. The corrected poses; raslam::map_io::WriteG2o(path, graph) would save them.
  const std::size_t shown = graph.size() < 5 ? graph.size() : 5;
  for (std::size_t v = 0; v < shown; ++v)
    std::printf("   pose %ld: x %.3f m  y %.3f m  theta %.3f rad\n", graph.ids[v], graph.poses[v].x(),
                graph.poses[v].y(), graph.poses[v].theta());
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "error: %s\n", e.what());
  return 1;
}
