#pragma once

#include <string>

namespace raslam {

/// The check of one field of an options struct, as every component's constructor validates its
/// options: throws std::invalid_argument("<options>.<field> must be <condition>") unless `ok`.
void RequireOption(const char* options, bool ok, const std::string& field, const std::string& condition);

}  // namespace raslam
