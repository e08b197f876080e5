#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "raslam/core/pose2.hpp"
#include "raslam/grid/occupancy_grid.hpp"

namespace raslam::grid {

// Every writer here is atomic: it writes a temporary beside the target and renames it into place
// (io::AtomicFile), so a reader never sees a partial file. Writers throw raslam::OutputError.

/// Pixel values of the PGM: what ROS map_saver writes for the three classes.
constexpr std::uint8_t kPgmFree = 254;
constexpr std::uint8_t kPgmOccupied = 0;
constexpr std::uint8_t kPgmUnknown = 205;
/// The thresholds written to the YAML. They describe the trinary pixel encoding (as map_saver
/// writes them), not the grid's options, which already decided each cell's class: map_server
/// reads 0 as occupied (1.0 > 0.65), 254 as free (0.004 < 0.196) and 205 as unknown (0.196078 is
/// neither), whereas a free_thresh of 0.25 would read unknown cells as free.
constexpr double kYamlOccupiedThresh = 0.65;
constexpr double kYamlFreeThresh = 0.196;

/// Writes the known part of the grid (known_bounds(), or one unknown cell at the origin when
/// nothing is known) as a ROS map_server map: `pgm_path` a binary P5 PGM with one pixel per cell
/// (kPgmFree / kPgmOccupied / kPgmUnknown, row 0 at the top = max y), then `yaml_path` naming
/// the image relative to the YAML's folder, with resolution, origin [x, y, 0.0] (the lower-left
/// corner of the image in the map frame), occupied_thresh, free_thresh, negate: 0, mode: trinary.
void WritePgmYaml(const OccupancyGrid& grid, const std::string& pgm_path,
                  const std::string& yaml_path);

/// A map_server map as read back.
struct PgmYamlMap {
  std::string image_path;  ///< the PGM, resolved against the YAML's folder
  int width = 0;           ///< pixels = cells
  int height = 0;
  double resolution_meters = 0.0;
  Eigen::Vector2d origin_meters = Eigen::Vector2d::Zero();  ///< lower-left corner of the image
  double origin_yaw_radians = 0.0;
  double occupied_thresh = kYamlOccupiedThresh;
  double free_thresh = kYamlFreeThresh;
  bool negate = false;
  std::string mode = "trinary";
  /// width x height cells, row-major from the bottom row (min y) up: cell (col, row) is centred
  /// at origin + ((col + ½)·r, (row + ½)·r). Classified as map_server does.
  std::vector<Occupancy> cells;

  Occupancy At(int col, int row) const {
    return cells[static_cast<std::size_t>(row) * static_cast<std::size_t>(width) +
                 static_cast<std::size_t>(col)];
  }
};

/// Reads a map_server YAML (image, resolution, origin required; occupied_thresh, free_thresh,
/// negate, mode optional; other keys ignored) and its 8-bit P5 PGM. Modes trinary and scale are
/// classified by the thresholds; raw is refused. Throws InputError with the file and line for
/// malformed YAML (line 0 for a missing key) or PGM (the header line, or 0 for the pixel data).
PgmYamlMap ReadPgmYaml(const std::string& yaml_path);

/// Writes the OcTree as an OctoMap binary file (.bt, readable by octovis and octomap::OcTree(path))
/// through OcTree::writeBinaryConst, which leaves the tree unpruned and unthresholded; cells are
/// stored as occupied (at or above occupied_probability) or free.
void WriteBt(const OccupancyGrid& grid, const std::string& path);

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
OccupancyGrid ReadBt(const std::string& path, OccupancyGridOptions options = {});

/// Where the PNG's pixels come from: the known area and the trajectory plus a 1 m margin, each
/// pixel a cells_per_pixel x cells_per_pixel block so that no side exceeds kPngMaxPixels.
struct PngWindow {
  CellBox cells;
  int cells_per_pixel = 1;
  int width_pixels = 0;
  int height_pixels = 0;
};
constexpr int kPngMaxPixels = 4000;
constexpr double kPngMarginMeters = 1.0;
PngWindow ComputePngWindow(const OccupancyGrid& grid,
                           const std::vector<Pose2>& trajectory_map_from_robot);

/// A point landmark to draw: a green disc of its radius (at least 2 pixels), map frame.
struct PngLandmark {
  Eigen::Vector2d position_meters = Eigen::Vector2d::Zero();
  double radius_meters = 0.0;
};

/// A straight segment to draw in blue (a loop edge between two keyframes), map frame.
struct PngSegment {
  Eigen::Vector2d from = Eigen::Vector2d::Zero();
  Eigen::Vector2d to = Eigen::Vector2d::Zero();
};

/// Writes an 8-bit RGB PNG of the map over ComputePngWindow: free white, occupied black, unknown
/// mid-grey (a subsampled pixel is occupied when any of its cells is, else free when any is),
/// row 0 at the top = max y, with the trajectory as a red polyline, the landmarks in green and
/// the segments in blue.
void WritePng(const std::string& path, const OccupancyGrid& grid,
              const std::vector<Pose2>& trajectory_map_from_robot,
              const std::vector<PngLandmark>& landmarks = {},
              const std::vector<PngSegment>& segments = {});

/// The same picture without an occupancy map (inputs without raw scans): a white field around
/// the trajectory and the landmarks with a margin of 5 m, `meters_per_pixel` a pixel (coarser when
/// a side would exceed kPngMaxPixels).
void WriteTrajectoryPng(const std::string& path, const std::vector<Pose2>& trajectory_map_from_robot,
                        const std::vector<PngLandmark>& landmarks, double meters_per_pixel = 0.2);

}  // namespace raslam::grid
