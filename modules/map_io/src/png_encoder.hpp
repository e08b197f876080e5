#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace raslam::map_io::internal {

/// The bytes of a PNG file (8-bit RGB, no interlace) of `rgb`: height rows of width pixels, top
/// row first, three bytes per pixel. Throws std::invalid_argument when the sizes disagree and
/// std::runtime_error when zlib fails.
std::string EncodePngRgb8(int width, int height, const std::vector<std::uint8_t>& rgb);

}  // namespace raslam::map_io::internal
