#include "raslam/map_io/map_png.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>

#include "png_encoder.hpp"
#include "raslam/core/errors.hpp"
#include "raslam/io/atomic_file.hpp"

namespace raslam::map_io {

using grid::CellBox;
using grid::Occupancy;
using grid::OccupancyGrid;

namespace {

struct Rgb {
  std::uint8_t r, g, b;
};
constexpr Rgb kFreeColor{255, 255, 255};
constexpr Rgb kOccupiedColor{0, 0, 0};
constexpr Rgb kUnknownColor{128, 128, 128};
constexpr Rgb kLandmarkColor{0, 160, 0};
constexpr Rgb kTrajectoryColor{255, 0, 0};
constexpr Rgb kSegmentColor{0, 90, 255};

class Canvas {
 public:
  Canvas(int width, int height)
      : width_(width),
        height_(height),
        pixels_(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3, 0) {}

  void Set(int x, int y, Rgb color) {
    if (x < 0 || y < 0 || x >= width_ || y >= height_) return;
    std::uint8_t* p = &pixels_[(static_cast<std::size_t>(y) * width_ + x) * 3];
    p[0] = color.r;
    p[1] = color.g;
    p[2] = color.b;
  }

  // Bresenham's line with a square brush of half-width `radius`.
  void Line(int x0, int y0, int x1, int y1, int radius, Rgb color) {
    const int dx = std::abs(x1 - x0), sx = x0 < x1 ? 1 : -1;
    const int dy = -std::abs(y1 - y0), sy = y0 < y1 ? 1 : -1;
    int error = dx + dy;
    while (true) {
      for (int by = -radius; by <= radius; ++by) {
        for (int bx = -radius; bx <= radius; ++bx) Set(x0 + bx, y0 + by, color);
      }
      if (x0 == x1 && y0 == y1) break;
      const int twice = 2 * error;
      if (twice >= dy) {
        error += dy;
        x0 += sx;
      }
      if (twice <= dx) {
        error += dx;
        y0 += sy;
      }
    }
  }

  const std::vector<std::uint8_t>& pixels() const { return pixels_; }

 private:
  int width_;
  int height_;
  std::vector<std::uint8_t> pixels_;
};

}  // namespace

PngWindow ComputePngWindow(const OccupancyGrid& grid,
                           const std::vector<Pose2>& trajectory_map_from_robot) {
  CellBox box = grid.known_bounds();
  // Poses beyond the representable square cannot be drawn; they are left out of the window.
  const double limit = 32767.0 * grid.resolution_meters();
  for (const Pose2& pose : trajectory_map_from_robot) {
    if (!(std::abs(pose.x()) < limit && std::abs(pose.y()) < limit)) continue;
    const Eigen::Vector2i cell = grid.CellOf(pose.translation());
    if (box.empty()) {
      box = {cell.x(), cell.y(), 1, 1};
      continue;
    }
    const int x0 = std::min(box.min_cx, cell.x()), y0 = std::min(box.min_cy, cell.y());
    const int x1 = std::max(box.max_cx(), cell.x()), y1 = std::max(box.max_cy(), cell.y());
    box = {x0, y0, x1 - x0 + 1, y1 - y0 + 1};
  }
  if (box.empty()) box = {0, 0, 1, 1};
  const int margin =
      std::max(2, static_cast<int>(std::ceil(kPngMarginMeters / grid.resolution_meters())));
  PngWindow window;
  window.cells = {box.min_cx - margin, box.min_cy - margin, box.width + 2 * margin,
                  box.height + 2 * margin};
  const int longest = std::max(window.cells.width, window.cells.height);
  window.cells_per_pixel = (longest + kPngMaxPixels - 1) / kPngMaxPixels;
  const int s = window.cells_per_pixel;
  window.width_pixels = (window.cells.width + s - 1) / s;
  window.height_pixels = (window.cells.height + s - 1) / s;
  return window;
}

namespace {

// Draws the trajectory and the landmarks; `pixel_of` maps a map-frame point to (column, row).
template <typename PixelOf>
void DrawTrajectoryAndLandmarks(Canvas& canvas, const std::vector<Pose2>& trajectory,
                                const std::vector<PngLandmark>& landmarks, double pixels_per_meter,
                                int line_radius, double limit, PixelOf&& pixel_of,
                                const std::vector<PngSegment>& segments = {}) {
  bool have_previous = false;
  Eigen::Vector2i previous;
  for (const Pose2& pose : trajectory) {
    if (!(std::abs(pose.x()) < limit && std::abs(pose.y()) < limit)) {
      have_previous = false;
      continue;
    }
    const Eigen::Vector2i pixel = pixel_of(pose.translation());
    const Eigen::Vector2i from = have_previous ? previous : pixel;
    canvas.Line(from.x(), from.y(), pixel.x(), pixel.y(), line_radius, kTrajectoryColor);
    previous = pixel;
    have_previous = true;
  }
  const auto inside = [&](const Eigen::Vector2d& p) { return std::abs(p.x()) < limit && std::abs(p.y()) < limit; };
  for (const PngSegment& segment : segments) {
    if (!inside(segment.from) || !inside(segment.to)) continue;
    const Eigen::Vector2i a = pixel_of(segment.from), b = pixel_of(segment.to);
    canvas.Line(a.x(), a.y(), b.x(), b.y(), std::max(0, line_radius - 1), kSegmentColor);
  }
  for (const PngLandmark& landmark : landmarks) {
    if (!(std::abs(landmark.position_meters.x()) < limit && std::abs(landmark.position_meters.y()) < limit))
      continue;
    const Eigen::Vector2i centre = pixel_of(landmark.position_meters);
    const int r = std::max(2, static_cast<int>(std::lround(landmark.radius_meters * pixels_per_meter)));
    for (int dy = -r; dy <= r; ++dy)
      for (int dx = -r; dx <= r; ++dx)
        if (dx * dx + dy * dy <= r * r) canvas.Set(centre.x() + dx, centre.y() + dy, kLandmarkColor);
  }
}

}  // namespace

void WriteTrajectoryPng(const std::string& path, const std::vector<Pose2>& trajectory,
                        const std::vector<PngLandmark>& landmarks, double meters_per_pixel) {
  if (!(meters_per_pixel > 0.0))
    throw std::invalid_argument("WriteTrajectoryPng: meters_per_pixel must be > 0");
  const double limit = 1e7;
  Eigen::Vector2d low = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector2d high = -low;
  const auto extend = [&](const Eigen::Vector2d& p) {
    if (!(std::abs(p.x()) < limit && std::abs(p.y()) < limit)) return;
    low = low.cwiseMin(p);
    high = high.cwiseMax(p);
  };
  for (const Pose2& pose : trajectory) extend(pose.translation());
  for (const PngLandmark& landmark : landmarks) extend(landmark.position_meters);
  if (!(low.x() <= high.x())) low = high = Eigen::Vector2d::Zero();
  low -= Eigen::Vector2d::Constant(5.0);
  high += Eigen::Vector2d::Constant(5.0);
  const Eigen::Vector2d extent = high - low;
  meters_per_pixel = std::max(meters_per_pixel, extent.maxCoeff() / kPngMaxPixels);
  const int width = static_cast<int>(std::ceil(extent.x() / meters_per_pixel));
  const int height = static_cast<int>(std::ceil(extent.y() / meters_per_pixel));
  Canvas canvas(width, height);
  for (int row = 0; row < height; ++row)
    for (int col = 0; col < width; ++col) canvas.Set(col, row, kFreeColor);
  const auto pixel_of = [&](const Eigen::Vector2d& p) {
    return Eigen::Vector2i(static_cast<int>(std::floor((p.x() - low.x()) / meters_per_pixel)),
                           static_cast<int>(std::floor((high.y() - p.y()) / meters_per_pixel)));
  };
  DrawTrajectoryAndLandmarks(canvas, trajectory, landmarks, 1.0 / meters_per_pixel,
                             1 + std::max(width, height) / 2000, limit, pixel_of);
  io::WriteFileAtomically(path, internal::EncodePngRgb8(width, height, canvas.pixels()));
}

void WritePng(const std::string& path, const OccupancyGrid& grid,
              const std::vector<Pose2>& trajectory_map_from_robot,
              const std::vector<PngLandmark>& landmarks, const std::vector<PngSegment>& segments) {
  const PngWindow window = ComputePngWindow(grid, trajectory_map_from_robot);
  const CellBox& cells = window.cells;
  const int s = window.cells_per_pixel;
  Canvas canvas(window.width_pixels, window.height_pixels);
  for (int row = 0; row < window.height_pixels; ++row) {
    const int top_cy = cells.max_cy() - row * s;
    const int bottom_cy = std::max(cells.min_cy, top_cy - s + 1);
    for (int col = 0; col < window.width_pixels; ++col) {
      const int left_cx = cells.min_cx + col * s;
      const int right_cx = std::min(cells.max_cx(), left_cx + s - 1);
      bool occupied = false, free = false;
      for (int cy = bottom_cy; cy <= top_cy && !occupied; ++cy) {
        for (int cx = left_cx; cx <= right_cx; ++cx) {
          const Occupancy occupancy = grid.CellOccupancy(cx, cy);
          if (occupancy == Occupancy::kOccupied) {
            occupied = true;
            break;
          }
          free = free || occupancy == Occupancy::kFree;
        }
      }
      canvas.Set(col, row, occupied ? kOccupiedColor : (free ? kFreeColor : kUnknownColor));
    }
  }

  const int radius = 1 + std::max(window.width_pixels, window.height_pixels) / 2000;
  const double inverse_resolution = 1.0 / grid.resolution_meters();
  const auto pixel_of = [&](const Eigen::Vector2d& p) {
    const double col = (p.x() * inverse_resolution - cells.min_cx) / s;
    const double row = (cells.max_cy() + 1 - p.y() * inverse_resolution) / s;
    return Eigen::Vector2i(static_cast<int>(std::floor(col)), static_cast<int>(std::floor(row)));
  };
  DrawTrajectoryAndLandmarks(canvas, trajectory_map_from_robot, landmarks, inverse_resolution / s,
                             radius, 32767.0 * grid.resolution_meters(), pixel_of, segments);
  io::WriteFileAtomically(
      path, internal::EncodePngRgb8(window.width_pixels, window.height_pixels, canvas.pixels()));
}

}  // namespace raslam::map_io
