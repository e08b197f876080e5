#pragma once

#include <stdexcept>

namespace raslam::tool {

/// Usage text of `raslam simulate`, for the tool's usage message.
extern const char* const kSimulateUsage;

/// A command line `raslam simulate` cannot make sense of; the dispatcher reports it as a usage error.
struct SimulateUsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// `raslam simulate --world office|park|campus --out DIR [options]`, arguments from argv[first]:
/// generates the world (sim::MakeWorld), drives the simulated robot along its route and writes
/// DIR/log.clf (ROBOTLASER1: run it with `raslam run`), DIR/truth.tum, DIR/relations.txt (exact,
/// sim::RelationsBySeconds: score a run with `raslam eval`) and DIR/world.txt (the world and the
/// robot in words); prints the same summary and the dead-reckoning error. Returns 0. Throws
/// SimulateUsageError, OutputError.
int SimulateCommand(int argc, char** argv, int first);

}  // namespace raslam::tool
