#pragma once

#include <string_view>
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

}  // namespace raslam::io::internal
