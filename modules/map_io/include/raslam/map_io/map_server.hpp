#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "raslam/grid/occupancy_grid.hpp"

namespace raslam::map_io {

// The ROS map_server format: a PGM image and the YAML that describes it. The writer is atomic: it
// writes a temporary beside each target and renames it into place (io::AtomicFile), so a reader
// never sees a partial file. It throws raslam::OutputError.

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
void WritePgmYaml(const grid::OccupancyGrid& grid, const std::string& pgm_path, const std::string& yaml_path);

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
  std::vector<grid::Occupancy> cells;

  grid::Occupancy At(int col, int row) const {
    return cells[static_cast<std::size_t>(row) * static_cast<std::size_t>(width) + static_cast<std::size_t>(col)];
  }
};

/// Reads a map_server YAML (image, resolution, origin required; occupied_thresh, free_thresh,
/// negate, mode optional; other keys ignored) and its 8-bit P5 PGM. Modes trinary and scale are
/// classified by the thresholds; raw is refused. Throws InputError with the file and line for
/// malformed YAML (line 0 for a missing key) or PGM (the header line, or 0 for the pixel data).
PgmYamlMap ReadPgmYaml(const std::string& yaml_path);

}  // namespace raslam::map_io
