#pragma once

#include <stdexcept>

namespace raslam::tool {

/// Usage text of `raslam optimize`, for the tool's usage message.
extern const char* const kOptimizeUsage;

/// A command line `raslam optimize` cannot make sense of; the dispatcher reports it as a usage error.
struct OptimizeUsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// `raslam optimize IN.g2o --out OUT.g2o [options]`, arguments from argv[first]: reads the graph,
/// initialises it, optimises it, writes it and prints χ² before and after, iterations and wall
/// times (a JSON object with --json). Returns the exit status: 0, or 1 when the linear system could
/// not be solved. Throws OptimizeUsageError, InputError, OutputError.
int OptimizeCommand(int argc, char** argv, int first);

}  // namespace raslam::tool
