#include "raslam/map_io/map_png.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "bitmap_font.hpp"
#include "canvas.hpp"
#include "png_encoder.hpp"
#include "raslam/core/errors.hpp"
#include "raslam/io/atomic_file.hpp"

namespace raslam::map_io {

using grid::CellBox;
using grid::Occupancy;
using grid::OccupancyGrid;
using internal::Canvas;
using internal::Rgb;

namespace {

constexpr Rgb kFreeColor{255, 255, 255};
constexpr Rgb kOccupiedColor{0, 0, 0};
constexpr Rgb kUnknownColor{128, 128, 128};
constexpr Rgb kLandmarkColor{0, 160, 0};
constexpr Rgb kTrajectoryColor{255, 0, 0};
constexpr Rgb kSegmentColor{0, 90, 255};
constexpr Rgb kInkColor{0, 0, 0};  // the scale bar and the words of the band under the map

// What a picture shows over its map, for the legend.
struct Drawn {
  bool path = false;
  bool loops = false;
  bool landmarks = false;
};

// Draws the trajectory, the segments and the landmarks; `pixel_of` maps a map-frame point to
// (column, row). Returns which of them had something to draw.
template <typename PixelOf>
Drawn DrawTrajectoryAndLandmarks(Canvas& canvas, const std::vector<Pose2>& trajectory,
                                 const std::vector<PngLandmark>& landmarks, double pixels_per_meter, int line_radius,
                                 double limit, PixelOf&& pixel_of, const std::vector<PngSegment>& segments = {}) {
  Drawn drawn;
  const auto inside = [&](const Eigen::Vector2d& p) { return std::abs(p.x()) < limit && std::abs(p.y()) < limit; };
  bool have_previous = false;
  Eigen::Vector2i previous;
  for (const Pose2& pose : trajectory) {
    if (!inside(pose.translation())) {
      have_previous = false;
      continue;
    }
    const Eigen::Vector2i pixel = pixel_of(pose.translation());
    const Eigen::Vector2i from = have_previous ? previous : pixel;
    canvas.Line(from.x(), from.y(), pixel.x(), pixel.y(), line_radius, kTrajectoryColor);
    previous = pixel;
    have_previous = drawn.path = true;
  }
  for (const PngSegment& segment : segments) {
    if (!inside(segment.from) || !inside(segment.to)) continue;
    const Eigen::Vector2i a = pixel_of(segment.from), b = pixel_of(segment.to);
    canvas.Line(a.x(), a.y(), b.x(), b.y(), std::max(0, line_radius - 1), kSegmentColor);
    drawn.loops = true;
  }
  for (const PngLandmark& landmark : landmarks) {
    if (!inside(landmark.position_meters)) continue;
    const Eigen::Vector2i centre = pixel_of(landmark.position_meters);
    const int r = std::max(2, static_cast<int>(std::lround(landmark.radius_meters * pixels_per_meter)));
    canvas.Disc(centre.x(), centre.y(), r, kLandmarkColor);
    drawn.landmarks = true;
  }
  return drawn;
}

// ---------------------------------------------------------------------------------------------
// The band under the map: the scale bar, then one legend entry per kind of thing drawn, laid out
// left to right in rows of the font's height. u is the font scale; every size is a multiple of it.

enum class Entry { kScaleBar, kPath, kLoops, kLandmarks };

struct BandItem {
  Entry entry;
  std::string text;
  int width = 0;
  int x = 0;  // top-left corner, in the band
  int y = 0;
};

struct Band {
  int width = 0;
  int height = 0;
  int scale = 1;
  int bar_pixels = 0;
  std::vector<BandItem> items;
};

constexpr int kSwatchUnits = 6;   // a legend entry's sample, before its word
constexpr int kGapUnits = 2;      // between a sample (or the bar) and its words
constexpr int kSpacingUnits = 5;  // between entries
constexpr int kPaddingUnits = 3;  // around the band's contents, and between its rows

// "20 m", "0.5 m": a length ScaleBarMeters gives, with the digits it needs.

std::string LengthLabel(double meters) {
  char text[32];
  if (meters >= 1.0) {
    std::snprintf(text, sizeof text, "%.0f m", meters);
  } else {
    const int decimals = static_cast<int>(std::ceil(-std::log10(meters) - 1e-9));
    std::snprintf(text, sizeof text, "%.*f m", decimals, meters);
  }
  return text;
}

// The band under a map `map_width` pixels wide at `pixels_per_meter`: the scale bar and the legend
// entries of what was drawn, placed in rows, and the band's size.
Band LayoutBand(int map_width, const PngStyle& style, double pixels_per_meter, const Drawn& drawn) {
  Band band;
  const int u = band.scale = style.font_scale;
  const double bar_meters = ScaleBarMeters(map_width / pixels_per_meter);
  band.bar_pixels = std::max(1, static_cast<int>(std::lround(bar_meters * pixels_per_meter)));
  const std::string label = LengthLabel(bar_meters);
  band.items.push_back({Entry::kScaleBar, label, band.bar_pixels + (kGapUnits + internal::TextWidth(label)) * u});
  const auto add = [&](Entry entry, const char* word) {
    band.items.push_back({entry, word, (kSwatchUnits + kGapUnits + internal::TextWidth(word)) * u});
  };
  if (drawn.path) add(Entry::kPath, "path");
  if (drawn.loops) add(Entry::kLoops, "loops");
  if (drawn.landmarks) add(Entry::kLandmarks, "landmarks");

  const int padding = kPaddingUnits * u;
  band.width = map_width;
  for (const BandItem& item : band.items) {
    band.width = std::max(band.width, item.width + 2 * padding);
  }
  int x = padding, y = padding;
  for (BandItem& item : band.items) {
    if (x > padding && x + item.width > band.width - padding) {
      x = padding;
      y += (internal::kGlyphHeight + kPaddingUnits) * u;
    }
    item.x = x;
    item.y = y;
    x += item.width + kSpacingUnits * u;
  }
  band.height = y + internal::kGlyphHeight * u + padding;
  return band;
}

// Draws the band with its top-left corner at (0, top), a one-pixel grey line above it.
void DrawBand(Canvas& canvas, int top, const Band& band) {
  canvas.Fill(0, top, canvas.width(), 1, kUnknownColor);
  const int u = band.scale;
  for (const BandItem& item : band.items) {
    const int x = item.x, y = top + item.y;
    int text_x = x + (kSwatchUnits + kGapUnits) * u;
    switch (item.entry) {
      case Entry::kScaleBar:  // a bar u thick with end ticks 5u tall, centred on the words
        canvas.Fill(x, y + 3 * u, band.bar_pixels, u, kInkColor);
        canvas.Fill(x, y + u, u, 5 * u, kInkColor);
        canvas.Fill(x + band.bar_pixels - u, y + u, u, 5 * u, kInkColor);
        text_x = x + band.bar_pixels + kGapUnits * u;
        break;
      case Entry::kPath:
        canvas.Fill(x, y + 5 * u / 2, kSwatchUnits * u, 2 * u, kTrajectoryColor);
        break;
      case Entry::kLoops:
        canvas.Fill(x, y + 3 * u, kSwatchUnits * u, u, kSegmentColor);
        break;
      case Entry::kLandmarks:
        canvas.Disc(x + 3 * u, y + 3 * u, 3 * u, kLandmarkColor);
        break;
    }
    canvas.Text(text_x, y, item.text, u, kInkColor);
  }
}

}  // namespace

PngStyle PngStyleFor(int width_pixels, int height_pixels) {
  const int longest = std::max(width_pixels, height_pixels);
  PngStyle style;
  style.line_radius_pixels = 1 + longest / 2000;
  style.wall_radius_pixels = longest / 1000;
  style.font_scale = std::max(1, (longest + 200) / 400);
  return style;
}

double ScaleBarMeters(double width_meters) {
  const double quarter = width_meters / 4.0;
  if (!(quarter > 0.01)) return 0.01;
  const double power = std::pow(10.0, std::floor(std::log10(quarter)));
  for (const double mantissa : {5.0, 2.0, 1.0}) {
    if (mantissa * power <= quarter * (1.0 + 1e-12)) return mantissa * power;
  }
  return power;  // not reached: power <= quarter
}

PngWindow ComputePngWindow(const OccupancyGrid& grid, const std::vector<Pose2>& trajectory_map_from_robot) {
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
  const int margin = std::max(2, static_cast<int>(std::ceil(kPngMarginMeters / grid.resolution_meters())));
  PngWindow window;
  window.cells = {box.min_cx - margin, box.min_cy - margin, box.width + 2 * margin, box.height + 2 * margin};
  const int longest = std::max(window.cells.width, window.cells.height);
  window.cells_per_pixel = (longest + kPngMaxPixels - 1) / kPngMaxPixels;
  const int s = window.cells_per_pixel;
  window.width_pixels = (window.cells.width + s - 1) / s;
  window.height_pixels = (window.cells.height + s - 1) / s;
  return window;
}

namespace {

// The map's pixels over `window`: free white, unknown grey, and every occupied pixel a dark
// square of half-width wall_radius (a subsampled pixel is occupied when any of its cells is,
// else free when any is).
void PaintGrid(Canvas& canvas, const OccupancyGrid& grid, const PngWindow& window, int wall_radius) {
  const CellBox& cells = window.cells;
  const int s = window.cells_per_pixel;
  std::vector<Eigen::Vector2i> walls;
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
      if (occupied) walls.emplace_back(col, row);
      canvas.Set(col, row, occupied ? kOccupiedColor : (free ? kFreeColor : kUnknownColor));
    }
  }
  for (const Eigen::Vector2i& wall : walls) {
    const int x0 = std::max(0, wall.x() - wall_radius), y0 = std::max(0, wall.y() - wall_radius);
    const int x1 = std::min(window.width_pixels - 1, wall.x() + wall_radius);
    const int y1 = std::min(window.height_pixels - 1, wall.y() + wall_radius);
    canvas.Fill(x0, y0, x1 - x0 + 1, y1 - y0 + 1, kOccupiedColor);
  }
}

// The picture: `map` at the top left, `band` below it, white where neither reaches.
std::string EncodeWithBand(const Canvas& map, const Band& band) {
  Canvas picture(band.width, map.height() + band.height, kFreeColor);
  picture.Paste(map, 0, 0);
  DrawBand(picture, map.height(), band);
  return internal::EncodePngRgb8(picture.width(), picture.height(), picture.pixels());
}

}  // namespace

void WriteTrajectoryPng(const std::string& path, const std::vector<Pose2>& trajectory,
                        const std::vector<PngLandmark>& landmarks, double meters_per_pixel) {
  if (!(meters_per_pixel > 0.0)) throw std::invalid_argument("WriteTrajectoryPng: meters_per_pixel must be > 0");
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
  const PngStyle style = PngStyleFor(width, height);
  const auto pixel_of = [&](const Eigen::Vector2d& p) {
    return Eigen::Vector2i(static_cast<int>(std::floor((p.x() - low.x()) / meters_per_pixel)),
                           static_cast<int>(std::floor((high.y() - p.y()) / meters_per_pixel)));
  };
  // The map first, on a canvas of its own size (drawing clips there), then the band below it.
  Canvas map(width, height, kFreeColor);
  const Drawn drawn = DrawTrajectoryAndLandmarks(map, trajectory, landmarks, 1.0 / meters_per_pixel,
                                                 style.line_radius_pixels, limit, pixel_of);
  const Band band = LayoutBand(width, style, 1.0 / meters_per_pixel, drawn);
  io::WriteFileAtomically(path, EncodeWithBand(map, band));
}

void WritePng(const std::string& path, const OccupancyGrid& grid, const std::vector<Pose2>& trajectory_map_from_robot,
              const std::vector<PngLandmark>& landmarks, const std::vector<PngSegment>& segments) {
  const PngWindow window = ComputePngWindow(grid, trajectory_map_from_robot);
  const CellBox& cells = window.cells;
  const int s = window.cells_per_pixel;
  const PngStyle style = PngStyleFor(window.width_pixels, window.height_pixels);
  Canvas map(window.width_pixels, window.height_pixels, kFreeColor);
  PaintGrid(map, grid, window, style.wall_radius_pixels);

  const double inverse_resolution = 1.0 / grid.resolution_meters();
  const auto pixel_of = [&](const Eigen::Vector2d& p) {
    const double col = (p.x() * inverse_resolution - cells.min_cx) / s;
    const double row = (cells.max_cy() + 1 - p.y() * inverse_resolution) / s;
    return Eigen::Vector2i(static_cast<int>(std::floor(col)), static_cast<int>(std::floor(row)));
  };
  const Drawn drawn =
      DrawTrajectoryAndLandmarks(map, trajectory_map_from_robot, landmarks, inverse_resolution / s,
                                 style.line_radius_pixels, 32767.0 * grid.resolution_meters(), pixel_of, segments);
  const Band band = LayoutBand(window.width_pixels, style, inverse_resolution / s, drawn);
  io::WriteFileAtomically(path, EncodeWithBand(map, band));
}

}  // namespace raslam::map_io
