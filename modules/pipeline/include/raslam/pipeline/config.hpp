#pragma once

#include <string>

#include "raslam/pipeline/runner.hpp"

namespace raslam::pipeline {

/// Reads a YAML configuration over `defaults`: sections `preprocess`, `odometry_noise`,
/// `scan_match` (with `icp` inside) and `submap`, keys named as the option fields. A key that is
/// not an option, or a value of the wrong type, is an InputError naming the file, line and key;
/// a value out of range is reported by the component that validates it.
RunOptions LoadRunOptions(const std::string& path, const RunOptions& defaults = {});

/// Every option of `options` as YAML, one key per line with its unit in a comment, and the
/// default after the unit where the value differs from it; reading the text back with
/// LoadRunOptions gives the same options.
std::string ToYaml(const RunOptions& options);

}  // namespace raslam::pipeline
