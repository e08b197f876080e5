#pragma once

// g2o's text format for 2D pose graphs:
//   VERTEX_SE2 id x y theta
//   EDGE_SE2 i j dx dy dtheta I11 I12 I13 I22 I23 I33    (pose j in the frame of pose i; upper
//                                                         triangle of the information, row-major)
//   FIX id                                               (the vertex held fixed)
// Blank lines and lines starting with '#' are skipped.

#include <cstddef>
#include <string>

#include "raslam/loop_closure/pose_graph.hpp"

namespace raslam::map_io {

struct G2oFile {
  /// Vertices in the order of their VERTEX_SE2 lines; without any, one per id the edges name, in
  /// ascending id order, at the identity (initialise them, loop_closure/initialization.hpp).
  /// Edges in file order. fixed_vertex: the FIX line's vertex, else index 0.
  loop_closure::PoseGraph graph;
  bool has_vertices = false;  ///< the file gave the poses
};

/// Reads a g2o file, gzip-compressed or plain. Throws InputError naming the file and line for a
/// line that is not one of the records above, a wrong field count, a number that does not parse or
/// is not finite, an information matrix that is not positive definite, an edge from a vertex to
/// itself, a duplicate vertex id, an edge or FIX naming an id without a VERTEX_SE2 line (when the
/// file has vertices), a second FIX; and naming the file alone when it cannot be read or holds no
/// vertex and no edge.
G2oFile ReadG2o(const std::string& path);

/// Writes the graph as VERTEX_SE2 and EDGE_SE2 lines with the graph's ids (FIX first when the
/// fixed vertex is not index 0), numbers with 17 significant digits so that reading it back gives
/// the same doubles. Plain text, written atomically: the file appears only when complete. Throws
/// OutputError.
void WriteG2o(const std::string& path, const loop_closure::PoseGraph& graph);

}  // namespace raslam::map_io
