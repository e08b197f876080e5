#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "raslam/core/pose2.hpp"
#include "raslam/grid/occupancy_grid.hpp"

namespace raslam::map_io {

// The map picture (map.png): 8-bit RGB PNG, written atomically (io::AtomicFile); writers throw
// raslam::OutputError.

/// Where the PNG's pixels come from: the known area and the trajectory plus a 1 m margin, each
/// pixel a cells_per_pixel x cells_per_pixel block so that no side exceeds kPngMaxPixels.
struct PngWindow {
  grid::CellBox cells;
  int cells_per_pixel = 1;
  int width_pixels = 0;
  int height_pixels = 0;
};
constexpr int kPngMaxPixels = 4000;
constexpr double kPngMarginMeters = 1.0;
PngWindow ComputePngWindow(const grid::OccupancyGrid& grid, const std::vector<Pose2>& trajectory_map_from_robot);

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

/// Sizes that grow with the picture, so that it stays legible shrunk to a screen: for a map of
/// width x height pixels, the half-width of the path (the loop edges one less), of the dark square
/// an occupied pixel is drawn as (0 below 1000 pixels), and the pixels of one font pixel.
struct PngStyle {
  int line_radius_pixels = 1;
  int wall_radius_pixels = 0;
  int font_scale = 1;
};
PngStyle PngStyleFor(int width_pixels, int height_pixels);

/// The scale bar's length for a map `width_meters` wide: the largest 1, 2 or 5 x 10^k metres not
/// over a quarter of the width, at least 0.01 m.
double ScaleBarMeters(double width_meters);

/// Writes an 8-bit RGB PNG of the map over ComputePngWindow: free white, occupied black, unknown
/// mid-grey (a subsampled pixel is occupied when any of its cells is, else free when any is),
/// row 0 at the top = max y, each occupied pixel widened to a square of PngStyle's wall radius,
/// with the trajectory as a red polyline, the landmarks in green and the segments in blue.
/// Below the map's height_pixels rows, behind a one-pixel grey line, a white band holds the scale
/// bar (ScaleBarMeters long, labelled "<length> m") and a legend naming the path, the loops and
/// the landmarks, each only when some of it was drawn. The band widens the picture when the map
/// is narrower than the band's widest entry; the map stays at the top left.
void WritePng(const std::string& path, const grid::OccupancyGrid& grid,
              const std::vector<Pose2>& trajectory_map_from_robot, const std::vector<PngLandmark>& landmarks = {},
              const std::vector<PngSegment>& segments = {});

/// The same picture without an occupancy map (inputs without raw scans): a white field around
/// the trajectory and the landmarks with a margin of 5 m, `meters_per_pixel` a pixel (coarser when
/// a side would exceed kPngMaxPixels), and the same band below it.
void WriteTrajectoryPng(const std::string& path, const std::vector<Pose2>& trajectory_map_from_robot,
                        const std::vector<PngLandmark>& landmarks, double meters_per_pixel = 0.2);

}  // namespace raslam::map_io
