#pragma once

#include <algorithm>
#include <array>
#include <charconv>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

namespace raslam::io::internal {

/// Field separators of the text formats we read (a '\n' never reaches here: lines are split first).
inline bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

/// Splits a line into its whitespace-separated fields; the views point into `line`.
inline void SplitFields(std::string_view line, std::vector<std::string_view>* fields) {
  fields->clear();
  const char* p = line.data();
  const char* const end = p + line.size();
  while (p < end) {
    while (p < end && IsSpace(*p)) ++p;
    if (p == end) break;
    const char* const begin = p;
    while (p < end && !IsSpace(*p)) ++p;
    fields->emplace_back(begin, static_cast<std::size_t>(p - begin));
  }
}

/// True when `text` can be written as one field of the text formats we write: not empty, no
/// separator or newline in it, and not starting with '#' (a comment line).
inline bool IsOneField(std::string_view text) {
  return !text.empty() && text[0] != '#' &&
         std::none_of(text.begin(), text.end(), [](char c) { return IsSpace(c) || c == '\n'; });
}

/// Appends `value` with `decimals` (at most 9) digits after the point, independent of the C locale.
inline void AppendFixed(double value, int decimals, std::string* out) {
  // The longest: a sign, the 309 digits of the largest double, the point and the decimals.
  std::array<char, 1 + std::numeric_limits<double>::max_exponent10 + 1 + 1 + 9> buffer;
  const auto [end, error] =
      std::to_chars(buffer.data(), buffer.data() + buffer.size(), value, std::chars_format::fixed, decimals);
  if (error != std::errc()) throw std::logic_error("AppendFixed: value too large");
  out->append(buffer.data(), end);
}

}  // namespace raslam::io::internal
