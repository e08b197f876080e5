#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace raslam::map_io::internal {

struct Rgb {
  std::uint8_t r, g, b;
};

/// An 8-bit RGB raster, row 0 at the top, for EncodePngRgb8. Drawing outside it is clipped.
class Canvas {
 public:
  Canvas(int width, int height, Rgb background);

  int width() const { return width_; }
  int height() const { return height_; }
  void Set(int x, int y, Rgb color);
  /// The w x h rectangle whose top-left pixel is (x, y).
  void Fill(int x, int y, int w, int h, Rgb color);
  /// Bresenham's line with a square brush of half-width `radius`.
  void Line(int x0, int y0, int x1, int y1, int radius, Rgb color);
  /// The pixels within `radius` of (cx, cy).
  void Disc(int cx, int cy, int radius, Rgb color);
  /// `text` in the bitmap font (bitmap_font.hpp), each font pixel a `scale` x `scale` block, the
  /// top-left corner of its first glyph at (x, y).
  void Text(int x, int y, const std::string& text, int scale, Rgb color);
  /// Copies `other` with its top-left pixel at (x, y).
  void Paste(const Canvas& other, int x, int y);

  const std::vector<std::uint8_t>& pixels() const { return pixels_; }

 private:
  int width_;
  int height_;
  std::vector<std::uint8_t> pixels_;
};

}  // namespace raslam::map_io::internal
