#include "canvas.hpp"

#include <algorithm>
#include <cstdlib>

#include "bitmap_font.hpp"

namespace raslam::map_io::internal {

Canvas::Canvas(int width, int height, Rgb background)
    : width_(width), height_(height), pixels_(static_cast<std::size_t>(width) * height * 3) {
  for (std::size_t i = 0; i < pixels_.size(); i += 3) {
    pixels_[i] = background.r;
    pixels_[i + 1] = background.g;
    pixels_[i + 2] = background.b;
  }
}

void Canvas::Set(int x, int y, Rgb color) {
  if (x < 0 || y < 0 || x >= width_ || y >= height_) return;
  std::uint8_t* p = &pixels_[(static_cast<std::size_t>(y) * width_ + x) * 3];
  p[0] = color.r;
  p[1] = color.g;
  p[2] = color.b;
}

void Canvas::Fill(int x, int y, int w, int h, Rgb color) {
  const int x1 = std::min(width_, x + w), y1 = std::min(height_, y + h);
  for (int row = std::max(0, y); row < y1; ++row) {
    for (int col = std::max(0, x); col < x1; ++col) Set(col, row, color);
  }
}

void Canvas::Line(int x0, int y0, int x1, int y1, int radius, Rgb color) {
  const int dx = std::abs(x1 - x0), sx = x0 < x1 ? 1 : -1;
  const int dy = -std::abs(y1 - y0), sy = y0 < y1 ? 1 : -1;
  int error = dx + dy;
  while (true) {
    Fill(x0 - radius, y0 - radius, 2 * radius + 1, 2 * radius + 1, color);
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

void Canvas::Disc(int cx, int cy, int radius, Rgb color) {
  for (int dy = -radius; dy <= radius; ++dy) {
    for (int dx = -radius; dx <= radius; ++dx) {
      if (dx * dx + dy * dy <= radius * radius) Set(cx + dx, cy + dy, color);
    }
  }
}

void Canvas::Text(int x, int y, const std::string& text, int scale, Rgb color) {
  for (const char c : text) {
    const auto rows = Glyph(c);
    for (int row = 0; row < kGlyphHeight; ++row) {
      for (int col = 0; col < kGlyphWidth; ++col) {
        if ((rows[row] >> (kGlyphWidth - 1 - col)) & 1u) {
          Fill(x + col * scale, y + row * scale, scale, scale, color);
        }
      }
    }
    x += kGlyphAdvance * scale;
  }
}

void Canvas::Paste(const Canvas& other, int x, int y) {
  for (int row = 0; row < other.height_; ++row) {
    for (int col = 0; col < other.width_; ++col) {
      const std::uint8_t* p = &other.pixels_[(static_cast<std::size_t>(row) * other.width_ + col) * 3];
      Set(x + col, y + row, Rgb{p[0], p[1], p[2]});
    }
  }
}

}  // namespace raslam::map_io::internal
