// libFuzzer harness: the input is a map.bt (the map `raslam run --mode localize --map DIR` and
// `--resume DIR` read) read by map_io::ReadBt. A map that reads is written back with map_io::WriteBt
// and read again, which must give the same resolution, known cells and occupied cells, and
// written once more the same bytes. InputError is the parser's answer to bad input; anything else
// escaping, a crash or a sanitizer report is a finding.

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <optional>
#include <string>
#include <string_view>

#include "fuzz_input.hpp"
#include "raslam/core/errors.hpp"
#include "raslam/grid/occupancy_grid.hpp"
#include "raslam/map_io/octomap_bt.hpp"

namespace {

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

bool SameBox(const raslam::grid::CellBox& a, const raslam::grid::CellBox& b) {
  return a.min_cx == b.min_cx && a.min_cy == b.min_cy && a.width == b.width && a.height == b.height;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = raslam::fuzz::ScratchFolder() + "/map.bt";
  static const std::string copy = raslam::fuzz::ScratchFolder() + "/copy.bt";
  static const std::string again = raslam::fuzz::ScratchFolder() + "/again.bt";
  raslam::fuzz::WriteBytes(path, std::string_view(reinterpret_cast<const char*>(data), size));
  std::optional<raslam::grid::OccupancyGrid> grid;
  try {
    grid.emplace(raslam::map_io::ReadBt(path));
  } catch (const raslam::InputError&) {
    return 0;
  }
  raslam::map_io::WriteBt(*grid, copy);
  const raslam::grid::OccupancyGrid back = raslam::map_io::ReadBt(copy);
  if (back.resolution_meters() != grid->resolution_meters()) std::abort();
  if (!SameBox(back.known_bounds(), grid->known_bounds())) std::abort();
  if (back.occupied_cells() != grid->occupied_cells()) std::abort();
  raslam::map_io::WriteBt(back, again);
  if (ReadBytes(again) != ReadBytes(copy)) std::abort();
  return 0;
}
