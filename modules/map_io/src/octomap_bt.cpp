#include "raslam/map_io/octomap_bt.hpp"

#include <cmath>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "number_text.hpp"
#include "raslam/core/errors.hpp"
#include "raslam/io/atomic_file.hpp"

namespace raslam::map_io {

using grid::OccupancyGrid;
using grid::OccupancyGridOptions;
using internal::ExactNumber;

void WriteBt(const OccupancyGrid& grid, const std::string& path) {
  // The header of OctoMap's binary format, then the nodes by OcTree::writeBinaryNode: what
  // writeBinaryConst writes, without its progress message on stderr (Debian's liboctomap is
  // built with its debug output on, and library code here does not print).
  // A tree of its own, gone when written: the grid does not keep one for the rest of the run.
  const std::unique_ptr<octomap::OcTree> built = grid.BuildTree();
  const octomap::OcTree& tree = *built;
  io::AtomicFile file(path);
  std::ostream& out = file.stream();
  out << "# Octomap OcTree binary file\n"
      << "# written by raslam\n"
      << "id " << tree.getTreeType() << "\n"
      << "size " << tree.size() << "\n"
      << "res " << ExactNumber(tree.getResolution()) << "\n"
      << "data\n";
  if (tree.getRoot() != nullptr) tree.writeBinaryNode(out, tree.getRoot());
  if (!out) throw OutputError(path, "writing the OcTree failed");
  file.Commit();
}

namespace {

// The node data of OctoMap's binary format (OccupancyOcTreeBase::writeBinaryNode): per inner
// node two bytes, two bits per child i (bits 2i and 2i + 1 of byte i / 4, read as the number
// bit(2i) + 2·bit(2i + 1)): 1 a free leaf, 2 an occupied leaf, 3 an inner node whose own bytes
// follow after its siblings', 0 unknown. Child i
// of a node at depth d sets bit 15 − d of the x key (i & 1), y key (i & 2) and z key (i & 4).
// Read here rather than by OcTree::readBinaryData, which recurses past the finest depth and reads
// on after the end of a truncated file.
class BtNodeReader {
 public:
  BtNodeReader(std::istream& in, const std::string& path, float occupied_log_odds, float free_log_odds,
               std::vector<OccupancyGrid::CellValue>* cells)
      : in_(in), path_(path), occupied_(occupied_log_odds), free_(free_log_odds), cells_(cells) {}

  void ReadNode(unsigned depth, unsigned kx, unsigned ky, unsigned kz) {
    unsigned char bytes[2];
    if (!in_.read(reinterpret_cast<char*>(bytes), 2))
      throw InputError(path_, 0, "the node data ends early (a truncated file)");
    unsigned inner[8];
    std::size_t inner_count = 0;
    for (unsigned child = 0; child < 8; ++child) {
      const unsigned bits = (bytes[child / 4] >> (2 * (child % 4))) & 3u;
      if (bits == 0) continue;
      const unsigned bit = 15 - depth;
      const unsigned cx = kx | ((child & 1u) << bit), cy = ky | (((child >> 1) & 1u) << bit),
                     cz = kz | (((child >> 2) & 1u) << bit);
      if (bits == 3) {
        if (depth + 1 >= 16)
          throw InputError(path_, 0, "an inner node below the finest depth (not an OcTree binary file)");
        inner[inner_count++] = child;
        continue;
      }
      if (depth + 1 != 16)
        throw InputError(path_, 0,
                         "a leaf above the finest depth: the tree was pruned, and raslam reads "
                         "the unpruned z = 0 layer it writes");
      if (cz != 32768)
        throw InputError(
            path_, 0, "a cell off the z = 0 layer (z key " + std::to_string(cz) + "): not a 2-D map written by raslam");
      cells_->push_back({static_cast<int>(cx) - 32768, static_cast<int>(cy) - 32768, bits == 2 ? occupied_ : free_});
    }
    for (std::size_t k = 0; k < inner_count; ++k) {
      const unsigned child = inner[k], bit = 15 - depth;
      ReadNode(depth + 1, kx | ((child & 1u) << bit), ky | (((child >> 1) & 1u) << bit),
               kz | (((child >> 2) & 1u) << bit));
    }
  }

 private:
  std::istream& in_;
  const std::string& path_;
  const float occupied_;
  const float free_;
  std::vector<OccupancyGrid::CellValue>* cells_;
};

// The grid for a map of the file's `resolution` (its header line `line`). Options invalid as given
// are the caller's std::invalid_argument; a resolution they cannot take (so fine that
// max_range_meters leaves the key range) is the file's InputError.
OccupancyGrid GridForMap(const std::string& path, std::size_t line, double resolution,
                         const OccupancyGridOptions& given) {
  OccupancyGridOptions options = given;
  options.resolution_meters = resolution;
  try {
    return OccupancyGrid(options);
  } catch (const std::invalid_argument& error) {
    const OccupancyGrid as_given(given);  // throws when `given` itself is invalid
    throw InputError(path, line,
                     "'res' " + ExactNumber(resolution) + " does not suit the grid options: " + error.what());
  }
}

}  // namespace

OccupancyGrid ReadBt(const std::string& path, OccupancyGridOptions options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, 0, "cannot open the map");
  std::string line;
  std::size_t line_number = 0;
  std::string id;
  double resolution = 0.0;
  std::size_t resolution_line = 0;
  bool have_size = false;
  while (true) {
    if (!std::getline(in, line)) throw InputError(path, line_number, "the header ends before its 'data' line");
    ++line_number;
    if (line_number == 1 && line.rfind("# Octomap OcTree binary file", 0) != 0)
      throw InputError(path, 1, "not an OctoMap binary file (no '# Octomap OcTree binary file' line)");
    if (line.empty() || line[0] == '#') continue;
    if (line == "data") break;
    std::istringstream fields(line);
    std::string key;
    fields >> key;
    if (key == "id") {
      fields >> id;
    } else if (key == "size") {
      std::size_t size = 0;
      have_size = static_cast<bool>(fields >> size);
      if (!have_size) throw InputError(path, line_number, "'size' needs a node count");
    } else if (key == "res") {
      if (!(fields >> resolution) || !(resolution > 0.0) || !std::isfinite(resolution))
        throw InputError(path, line_number, "'res' needs a positive resolution in metres");
      resolution_line = line_number;
    } else {
      throw InputError(path, line_number, "unknown header line '" + line + "'");
    }
  }
  if (id != "OcTree") throw InputError(path, 0, "the tree type is '" + id + "', not OcTree");
  if (!(resolution > 0.0) || !have_size) throw InputError(path, 0, "the header has no 'res' or no 'size' line");
  OccupancyGrid grid = GridForMap(path, resolution_line, resolution, options);
  std::vector<OccupancyGrid::CellValue> cells;
  const float occupied = octomap::logodds(options.clamp_max_probability);
  const float free = octomap::logodds(options.clamp_min_probability);
  if (in.peek() != std::char_traits<char>::eof()) BtNodeReader(in, path, occupied, free, &cells).ReadNode(0, 0, 0, 0);
  try {
    grid.Restore(cells);
  } catch (const std::out_of_range& e) {
    throw InputError(path, 0, e.what());
  }
  return grid;
}

}  // namespace raslam::map_io
