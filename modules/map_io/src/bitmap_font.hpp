#pragma once

#include <array>
#include <cstdint>
#include <string>

namespace raslam::map_io::internal {

/// A 5 x 9 bitmap font of the few characters the map picture writes: the digits, '.', ' ' and the
/// lower-case letters of its labels ("m", "path", "loops", "landmarks"). Rows 0-6 are above the
/// baseline, rows 7-8 the descenders.
constexpr int kGlyphWidth = 5;
constexpr int kGlyphHeight = 9;
constexpr int kGlyphAdvance = kGlyphWidth + 1;  ///< one blank column between glyphs

/// The glyph's rows, top first; bit 4 of a row is its leftmost column. A character the font does
/// not have is blank.
std::array<std::uint8_t, kGlyphHeight> Glyph(char c);

/// The width of `text` in font pixels: kGlyphAdvance a character, without the trailing blank.
int TextWidth(const std::string& text);

}  // namespace raslam::map_io::internal
