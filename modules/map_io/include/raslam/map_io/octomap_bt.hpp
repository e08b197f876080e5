#pragma once

#include <string>

#include "raslam/grid/occupancy_grid.hpp"

namespace raslam::map_io {

// OctoMap's binary format (.bt) of a grid. The writer is atomic (io::AtomicFile) and throws
// raslam::OutputError.

/// Writes the OcTree as an OctoMap binary file (.bt, readable by octovis and octomap::OcTree(path))
/// through OcTree::writeBinaryConst, which leaves the tree unpruned and unthresholded; cells are
/// stored as occupied (at or above occupied_probability) or free.
void WriteBt(const grid::OccupancyGrid& grid, const std::string& path);

/// Reads a map written by WriteBt back into a new grid: `options` with the resolution of the
/// file. An OctoMap binary file keeps each cell as occupied or free only, so occupied cells come
/// back at the clamping maximum and free cells at the clamping minimum of `options`: the same
/// occupied cells and distance field as the grid that was written, but cells it had observed
/// without deciding (between the free and occupied thresholds) come back free, as OctoMap wrote
/// them. Reads the z = 0 layer
/// as OccupancyGrid keeps it; a pruned tree (leaves above the finest depth) or cells off that
/// layer are refused. Throws InputError naming the file and the header line (0 for the node
/// data), also for a resolution `options` cannot take (so fine that max_range_meters leaves the
/// representable square), and std::invalid_argument when `options` are invalid as given.
grid::OccupancyGrid ReadBt(const std::string& path, grid::OccupancyGridOptions options = {});

}  // namespace raslam::map_io
