#pragma once

#include <charconv>
#include <string>

namespace raslam::map_io::internal {

/// The shortest decimal that reads back as exactly `value` (%g-style: 0.0005, 1e-05). Independent
/// of the locale.
inline std::string ExactNumber(double value) {
  char buffer[32];
  return std::string(buffer, std::to_chars(buffer, buffer + sizeof(buffer), value, std::chars_format::general).ptr);
}

}  // namespace raslam::map_io::internal
