// libFuzzer harness for map_io::ReadPgmYaml, which reads a map_server map.yaml and the image it
// names. The input is split at a line reading exactly "%%" into map.yaml and map.pgm (the image
// the seeds' YAML names). A map that reads must hold one cell per pixel. InputError is the
// parser's answer to bad input; anything else escaping, a crash or a sanitizer report is a
// finding.

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

#include "fuzz_input.hpp"
#include "raslam/core/errors.hpp"
#include "raslam/map_io/map_server.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string yaml = raslam::fuzz::ScratchFolder() + "/map.yaml";
  static const std::string pgm = raslam::fuzz::ScratchFolder() + "/map.pgm";
  const std::vector<std::string_view> parts = raslam::fuzz::SplitParts(data, size, 2);
  raslam::fuzz::WriteBytes(yaml, parts[0]);
  raslam::fuzz::WriteBytes(pgm, parts[1]);
  raslam::map_io::PgmYamlMap map;
  try {
    map = raslam::map_io::ReadPgmYaml(yaml);
  } catch (const raslam::InputError&) {
    return 0;
  }
  if (map.width <= 0 || map.height <= 0) std::abort();
  if (map.cells.size() != static_cast<std::size_t>(map.width) * static_cast<std::size_t>(map.height)) std::abort();
  return 0;
}
