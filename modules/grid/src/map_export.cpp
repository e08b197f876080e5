#include "raslam/grid/map_export.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <limits>
#include <stdexcept>
#include <system_error>

#include "png_encoder.hpp"
#include "raslam/core/errors.hpp"
#include "raslam/io/atomic_file.hpp"

namespace raslam::grid {
namespace {

// ---------------------------------------------------------------------------------------------
// Shared helpers.

// The shortest decimal that reads back within 1e-12 (relative) of `value`: -26.4, not the exact
// -26.400000000000002 that -528 x 0.05 is. Independent of the locale.
std::string FormatNumber(double value) {
  char buffer[64];
  for (int precision = 1; precision <= 17; ++precision) {
    const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value,
                                      std::chars_format::general, precision);
    double back = 0.0;
    std::from_chars(buffer, result.ptr, back);
    if (std::abs(back - value) <= 1e-12 * std::max(1.0, std::abs(value)) || precision == 17) {
      std::string text(buffer, result.ptr);
      if (text.find_first_of(".e") == std::string::npos) text += ".0";  // a float to YAML too
      return text;
    }
  }
  return std::string();  // not reached
}

// The shortest decimal that reads back as exactly `value` (%g-style: 0.0005, 1e-05). Independent
// of the locale.
std::string ExactNumber(double value) {
  char buffer[32];
  return std::string(
      buffer, std::to_chars(buffer, buffer + sizeof(buffer), value, std::chars_format::general).ptr);
}

CellBox ExportBox(const OccupancyGrid& grid) {
  const CellBox& known = grid.known_bounds();
  return known.empty() ? CellBox{0, 0, 1, 1} : known;
}

bool ReadWholeFile(const std::string& path, std::string* contents) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) return false;
  *contents = text.str();
  return true;
}

// ---------------------------------------------------------------------------------------------
// YAML writing.

bool IsPlainScalar(const std::string& text) {
  if (text.empty()) return false;
  const unsigned char first = static_cast<unsigned char>(text.front());
  if (!(std::isalnum(first) || first == '.' || first == '_' || first == '/')) return false;
  return std::all_of(text.begin(), text.end(), [](char c) {
    const unsigned char u = static_cast<unsigned char>(c);
    return std::isalnum(u) || u == '.' || u == '_' || u == '/' || u == '-' || u == '+';
  });
}

std::string YamlString(const std::string& text) {
  if (IsPlainScalar(text)) return text;
  std::string quoted = "\"";
  for (const char c : text) {
    if (c == '"' || c == '\\') quoted.push_back('\\');
    quoted.push_back(c);
  }
  return quoted + "\"";
}

// The image as map_server resolves it: relative to the YAML's folder.
std::string ImageReference(const std::string& pgm_path, const std::string& yaml_path) {
  namespace fs = std::filesystem;
  const fs::path pgm = fs::absolute(pgm_path).lexically_normal();
  const fs::path folder = fs::absolute(yaml_path).lexically_normal().parent_path();
  const fs::path relative = pgm.lexically_relative(folder);
  return relative.empty() ? pgm.generic_string() : relative.generic_string();
}

// ---------------------------------------------------------------------------------------------
// YAML reading: the flat "key: value" subset map_server files use.

std::string Trim(const std::string& text) {
  const auto begin = text.find_first_not_of(" \t");
  if (begin == std::string::npos) return "";
  const auto end = text.find_last_not_of(" \t");
  return text.substr(begin, end - begin + 1);
}

std::string StripComment(const std::string& line) {
  char quote = '\0';
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quote != '\0') {
      if (c == '\\' && quote == '"') {
        ++i;
      } else if (c == quote) {
        quote = '\0';
      }
    } else if (c == '"' || c == '\'') {
      quote = c;
    } else if (c == '#' && (i == 0 || line[i - 1] == ' ' || line[i - 1] == '\t')) {
      return line.substr(0, i);
    }
  }
  return line;
}

class YamlLine {
 public:
  YamlLine(const std::string& file, std::size_t line) : file_(file), line_(line) {}

  [[noreturn]] void Fail(const std::string& message) const {
    throw InputError(file_, line_, message);
  }

  double Number(const std::string& text, const std::string& key) const {
    double value = 0.0;
    const char* end = text.data() + text.size();
    const auto result = std::from_chars(text.data(), end, value);
    if (text.empty() || result.ec != std::errc() || result.ptr != end || !std::isfinite(value)) {
      Fail(key + ": not a finite number: '" + text + "'");
    }
    return value;
  }

  std::string String(const std::string& text, const std::string& key) const {
    if (text.empty()) Fail(key + ": empty value");
    const char quote = text.front();
    if (quote != '"' && quote != '\'') return text;
    if (text.size() < 2 || text.back() != quote) Fail(key + ": unterminated quoted string");
    std::string value;
    for (std::size_t i = 1; i + 1 < text.size(); ++i) {
      const char c = text[i];
      if (quote == '"' && c == '\\' && i + 2 < text.size()) {
        value.push_back(text[++i]);
      } else if (quote == '\'' && c == '\'' && i + 2 < text.size() && text[i + 1] == '\'') {
        value.push_back(text[++i]);
      } else {
        value.push_back(c);
      }
    }
    if (value.empty()) Fail(key + ": empty value");
    return value;
  }

 private:
  const std::string& file_;
  std::size_t line_;
};

void ParseYaml(const std::string& yaml_path, PgmYamlMap* map) {
  std::string text;
  if (!ReadWholeFile(yaml_path, &text)) throw InputError(yaml_path, 0, "cannot read the file");
  std::map<std::string, std::size_t> seen;
  std::istringstream lines(text);
  std::string raw;
  std::size_t number = 0;
  std::string image;
  while (std::getline(lines, raw)) {
    ++number;
    const YamlLine at(yaml_path, number);
    if (!raw.empty() && raw.back() == '\r') raw.pop_back();
    const std::string line = Trim(StripComment(raw));
    if (line.empty() || line == "---" || line == "...") continue;
    std::size_t colon = line.find(':');
    while (colon != std::string::npos && colon + 1 < line.size() && line[colon + 1] != ' ' &&
           line[colon + 1] != '\t') {
      colon = line.find(':', colon + 1);
    }
    if (colon == std::string::npos) at.Fail("expected 'key: value', got '" + line + "'");
    const std::string key = Trim(line.substr(0, colon));
    const std::string value = Trim(line.substr(colon + 1));
    if (key.empty()) at.Fail("empty key");
    if (!seen.emplace(key, number).second) at.Fail("duplicate key '" + key + "'");

    if (key == "image") {
      image = at.String(value, key);
    } else if (key == "resolution") {
      map->resolution_meters = at.Number(value, key);
      if (!(map->resolution_meters > 0.0)) at.Fail("resolution: must be positive");
    } else if (key == "origin") {
      if (value.size() < 2 || value.front() != '[' || value.back() != ']') {
        at.Fail("origin: expected [x, y, yaw], got '" + value + "'");
      }
      std::vector<double> numbers;
      std::istringstream items(value.substr(1, value.size() - 2));
      std::string item;
      while (std::getline(items, item, ',')) numbers.push_back(at.Number(Trim(item), key));
      if (numbers.size() != 3) at.Fail("origin: expected 3 numbers [x, y, yaw]");
      map->origin_meters = {numbers[0], numbers[1]};
      map->origin_yaw_radians = numbers[2];
    } else if (key == "occupied_thresh" || key == "free_thresh") {
      const double threshold = at.Number(value, key);
      if (threshold < 0.0 || threshold > 1.0) at.Fail(key + ": must be in [0, 1]");
      (key == "occupied_thresh" ? map->occupied_thresh : map->free_thresh) = threshold;
    } else if (key == "negate") {
      if (value == "0" || value == "false") {
        map->negate = false;
      } else if (value == "1" || value == "true") {
        map->negate = true;
      } else {
        at.Fail("negate: expected 0 or 1, got '" + value + "'");
      }
    } else if (key == "mode") {
      map->mode = at.String(value, key);
      if (map->mode == "raw") at.Fail("mode: raw is not supported");
      if (map->mode != "trinary" && map->mode != "scale") {
        at.Fail("mode: expected trinary or scale, got '" + map->mode + "'");
      }
    }
  }
  for (const char* required : {"image", "resolution", "origin"}) {
    if (seen.count(required) == 0) {
      throw InputError(yaml_path, 0, std::string("missing key '") + required + "'");
    }
  }
  if (map->free_thresh > map->occupied_thresh) {
    throw InputError(yaml_path, seen["free_thresh"], "free_thresh exceeds occupied_thresh");
  }
  namespace fs = std::filesystem;
  const fs::path image_path(image);
  map->image_path = image_path.is_absolute()
                        ? image_path.string()
                        : (fs::path(yaml_path).parent_path() / image_path).string();
}

// ---------------------------------------------------------------------------------------------
// PGM reading.

class PgmHeader {
 public:
  PgmHeader(const std::string& path, const std::string& data) : path_(path), data_(data) {}

  // The next whitespace-separated header token, skipping '#' comments.
  std::string Token() {
    while (pos_ < data_.size()) {
      const char c = data_[pos_];
      if (c == '#') {
        while (pos_ < data_.size() && data_[pos_] != '\n') ++pos_;
      } else if (std::isspace(static_cast<unsigned char>(c))) {
        if (c == '\n') ++line_;
        ++pos_;
      } else {
        break;
      }
    }
    std::string token;
    while (pos_ < data_.size() && !std::isspace(static_cast<unsigned char>(data_[pos_])) &&
           data_[pos_] != '#') {
      token.push_back(data_[pos_++]);
    }
    if (token.empty()) Fail("truncated header");
    return token;
  }

  int Integer(const char* what, int max_value) {
    const std::string token = Token();
    int value = 0;
    const char* end = token.data() + token.size();
    const auto result = std::from_chars(token.data(), end, value);
    if (result.ec != std::errc() || result.ptr != end || value <= 0 || value > max_value) {
      Fail(std::string(what) + ": expected an integer in [1, " + std::to_string(max_value) +
           "], got '" + token + "'");
    }
    return value;
  }

  // After the maximum value comes exactly one whitespace byte, then the pixels.
  std::size_t DataStart() {
    if (pos_ >= data_.size() || !std::isspace(static_cast<unsigned char>(data_[pos_]))) {
      Fail("expected one whitespace byte before the pixel data");
    }
    return pos_ + 1;
  }

  std::size_t line() const { return line_; }
  [[noreturn]] void Fail(const std::string& message) const {
    throw InputError(path_, line_, message);
  }

 private:
  const std::string& path_;
  const std::string& data_;
  std::size_t pos_ = 0;
  std::size_t line_ = 1;
};

void ReadPgm(PgmYamlMap* map) {
  const std::string& path = map->image_path;
  std::string data;
  if (!ReadWholeFile(path, &data)) throw InputError(path, 0, "cannot read the image");
  PgmHeader header(path, data);
  const std::string magic = header.Token();
  if (magic != "P5") header.Fail("not a binary PGM (P5): magic '" + magic + "'");
  constexpr int kMaxSide = 1 << 20;
  map->width = header.Integer("width", kMaxSide);
  map->height = header.Integer("height", kMaxSide);
  const int max_value = header.Integer("maximum value (8-bit only)", 255);
  const std::size_t start = header.DataStart();
  const std::size_t count =
      static_cast<std::size_t>(map->width) * static_cast<std::size_t>(map->height);
  if (data.size() - start < count) {
    throw InputError(path, 0,
                     "pixel data: expected " + std::to_string(count) + " bytes, found " +
                         std::to_string(data.size() - start));
  }
  map->cells.assign(count, Occupancy::kUnknown);
  const std::size_t width = static_cast<std::size_t>(map->width);
  for (std::size_t row = 0; row < static_cast<std::size_t>(map->height); ++row) {
    const std::size_t map_row = static_cast<std::size_t>(map->height) - 1 - row;  // top first
    for (std::size_t col = 0; col < width; ++col) {
      const double value = static_cast<unsigned char>(data[start + row * width + col]);
      // map_server: occupancy = (max - value) / max, or value / max when negated.
      const double occupancy = map->negate ? value / max_value : (max_value - value) / max_value;
      Occupancy& cell = map->cells[map_row * width + col];
      if (occupancy > map->occupied_thresh) {
        cell = Occupancy::kOccupied;
      } else if (occupancy < map->free_thresh) {
        cell = Occupancy::kFree;
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------
// PNG rendering.

struct Rgb {
  std::uint8_t r, g, b;
};
constexpr Rgb kFreeColor{255, 255, 255};
constexpr Rgb kOccupiedColor{0, 0, 0};
constexpr Rgb kUnknownColor{128, 128, 128};
constexpr Rgb kLandmarkColor{0, 160, 0};
constexpr Rgb kTrajectoryColor{255, 0, 0};
constexpr Rgb kSegmentColor{0, 90, 255};

class Canvas {
 public:
  Canvas(int width, int height)
      : width_(width),
        height_(height),
        pixels_(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3, 0) {}

  void Set(int x, int y, Rgb color) {
    if (x < 0 || y < 0 || x >= width_ || y >= height_) return;
    std::uint8_t* p = &pixels_[(static_cast<std::size_t>(y) * width_ + x) * 3];
    p[0] = color.r;
    p[1] = color.g;
    p[2] = color.b;
  }

  // Bresenham's line with a square brush of half-width `radius`.
  void Line(int x0, int y0, int x1, int y1, int radius, Rgb color) {
    const int dx = std::abs(x1 - x0), sx = x0 < x1 ? 1 : -1;
    const int dy = -std::abs(y1 - y0), sy = y0 < y1 ? 1 : -1;
    int error = dx + dy;
    while (true) {
      for (int by = -radius; by <= radius; ++by) {
        for (int bx = -radius; bx <= radius; ++bx) Set(x0 + bx, y0 + by, color);
      }
      if (x0 == x1 && y0 == y1) break;
      const int twice = 2 * error;
      if (twice >= dy) {
        error += dy;
        x0 += sx;
      }
      if (twice <= dx) {
        error += dx;
        y0 += sy;
      }
    }
  }

  const std::vector<std::uint8_t>& pixels() const { return pixels_; }

 private:
  int width_;
  int height_;
  std::vector<std::uint8_t> pixels_;
};

}  // namespace

void WritePgmYaml(const OccupancyGrid& grid, const std::string& pgm_path,
                  const std::string& yaml_path) {
  const CellBox box = ExportBox(grid);
  std::string pgm =
      "P5\n" + std::to_string(box.width) + " " + std::to_string(box.height) + "\n255\n";
  pgm.reserve(pgm.size() + static_cast<std::size_t>(box.width) * box.height);
  for (int cy = box.max_cy(); cy >= box.min_cy; --cy) {  // row 0 = top = max y
    for (int cx = box.min_cx; cx <= box.max_cx(); ++cx) {
      switch (grid.CellOccupancy(cx, cy)) {
        case Occupancy::kFree:
          pgm.push_back(static_cast<char>(kPgmFree));
          break;
        case Occupancy::kOccupied:
          pgm.push_back(static_cast<char>(kPgmOccupied));
          break;
        case Occupancy::kUnknown:
          pgm.push_back(static_cast<char>(kPgmUnknown));
          break;
      }
    }
  }
  io::WriteFileAtomically(pgm_path, pgm);

  const Eigen::Vector2d origin = grid.CellCorner(box.min_cx, box.min_cy);
  std::ostringstream yaml;
  yaml << "image: " << YamlString(ImageReference(pgm_path, yaml_path)) << "\n"
       << "resolution: " << FormatNumber(grid.resolution_meters()) << "\n"
       << "origin: [" << FormatNumber(origin.x()) << ", " << FormatNumber(origin.y()) << ", 0.0]\n"
       << "negate: 0\n"
       << "occupied_thresh: " << FormatNumber(kYamlOccupiedThresh) << "\n"
       << "free_thresh: " << FormatNumber(kYamlFreeThresh) << "\n"
       << "mode: trinary\n";
  io::WriteFileAtomically(yaml_path, yaml.str());
}

PgmYamlMap ReadPgmYaml(const std::string& yaml_path) {
  PgmYamlMap map;
  ParseYaml(yaml_path, &map);
  ReadPgm(&map);
  return map;
}

void WriteBt(const OccupancyGrid& grid, const std::string& path) {
  // The header of OctoMap's binary format, then the nodes by OcTree::writeBinaryNode: what
  // writeBinaryConst writes, without its progress message on stderr (Debian's liboctomap is
  // built with its debug output on, and library code here does not print).
  const octomap::OcTree& tree = grid.tree();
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
        throw InputError(path_, 0, "a leaf above the finest depth: the tree was pruned, and raslam reads "
                                   "the unpruned z = 0 layer it writes");
      if (cz != 32768)
        throw InputError(path_, 0, "a cell off the z = 0 layer (z key " + std::to_string(cz) +
                                       "): not a 2-D map written by raslam");
      cells_->push_back({static_cast<int>(cx) - 32768, static_cast<int>(cy) - 32768,
                         bits == 2 ? occupied_ : free_});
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
    throw InputError(path, line, "'res' " + ExactNumber(resolution) +
                                     " does not suit the grid options: " + error.what());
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
    if (!std::getline(in, line))
      throw InputError(path, line_number, "the header ends before its 'data' line");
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

PngWindow ComputePngWindow(const OccupancyGrid& grid,
                           const std::vector<Pose2>& trajectory_map_from_robot) {
  CellBox box = grid.known_bounds();
  // Poses beyond the representable square cannot be drawn; they are left out of the window.
  const double limit = 32767.0 * grid.resolution_meters();
  for (const Pose2& pose : trajectory_map_from_robot) {
    if (!(std::abs(pose.x()) < limit && std::abs(pose.y()) < limit)) continue;
    const Eigen::Vector2i cell = grid.CellOf(pose.translation());
    if (box.empty()) {
      box = {cell.x(), cell.y(), 1, 1};
      continue;
    }
    const int x0 = std::min(box.min_cx, cell.x()), y0 = std::min(box.min_cy, cell.y());
    const int x1 = std::max(box.max_cx(), cell.x()), y1 = std::max(box.max_cy(), cell.y());
    box = {x0, y0, x1 - x0 + 1, y1 - y0 + 1};
  }
  if (box.empty()) box = {0, 0, 1, 1};
  const int margin =
      std::max(2, static_cast<int>(std::ceil(kPngMarginMeters / grid.resolution_meters())));
  PngWindow window;
  window.cells = {box.min_cx - margin, box.min_cy - margin, box.width + 2 * margin,
                  box.height + 2 * margin};
  const int longest = std::max(window.cells.width, window.cells.height);
  window.cells_per_pixel = (longest + kPngMaxPixels - 1) / kPngMaxPixels;
  const int s = window.cells_per_pixel;
  window.width_pixels = (window.cells.width + s - 1) / s;
  window.height_pixels = (window.cells.height + s - 1) / s;
  return window;
}

namespace {

// Draws the trajectory and the landmarks; `pixel_of` maps a map-frame point to (column, row).
template <typename PixelOf>
void DrawTrajectoryAndLandmarks(Canvas& canvas, const std::vector<Pose2>& trajectory,
                                const std::vector<PngLandmark>& landmarks, double pixels_per_meter,
                                int line_radius, double limit, PixelOf&& pixel_of,
                                const std::vector<PngSegment>& segments = {}) {
  bool have_previous = false;
  Eigen::Vector2i previous;
  for (const Pose2& pose : trajectory) {
    if (!(std::abs(pose.x()) < limit && std::abs(pose.y()) < limit)) {
      have_previous = false;
      continue;
    }
    const Eigen::Vector2i pixel = pixel_of(pose.translation());
    const Eigen::Vector2i from = have_previous ? previous : pixel;
    canvas.Line(from.x(), from.y(), pixel.x(), pixel.y(), line_radius, kTrajectoryColor);
    previous = pixel;
    have_previous = true;
  }
  const auto inside = [&](const Eigen::Vector2d& p) { return std::abs(p.x()) < limit && std::abs(p.y()) < limit; };
  for (const PngSegment& segment : segments) {
    if (!inside(segment.from) || !inside(segment.to)) continue;
    const Eigen::Vector2i a = pixel_of(segment.from), b = pixel_of(segment.to);
    canvas.Line(a.x(), a.y(), b.x(), b.y(), std::max(0, line_radius - 1), kSegmentColor);
  }
  for (const PngLandmark& landmark : landmarks) {
    if (!(std::abs(landmark.position_meters.x()) < limit && std::abs(landmark.position_meters.y()) < limit))
      continue;
    const Eigen::Vector2i centre = pixel_of(landmark.position_meters);
    const int r = std::max(2, static_cast<int>(std::lround(landmark.radius_meters * pixels_per_meter)));
    for (int dy = -r; dy <= r; ++dy)
      for (int dx = -r; dx <= r; ++dx)
        if (dx * dx + dy * dy <= r * r) canvas.Set(centre.x() + dx, centre.y() + dy, kLandmarkColor);
  }
}

}  // namespace

void WriteTrajectoryPng(const std::string& path, const std::vector<Pose2>& trajectory,
                        const std::vector<PngLandmark>& landmarks, double meters_per_pixel) {
  if (!(meters_per_pixel > 0.0))
    throw std::invalid_argument("WriteTrajectoryPng: meters_per_pixel must be > 0");
  const double limit = 1e7;
  Eigen::Vector2d low = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector2d high = -low;
  const auto extend = [&](const Eigen::Vector2d& p) {
    if (!(std::abs(p.x()) < limit && std::abs(p.y()) < limit)) return;
    low = low.cwiseMin(p);
    high = high.cwiseMax(p);
  };
  for (const Pose2& pose : trajectory) extend(pose.translation());
  for (const PngLandmark& landmark : landmarks) extend(landmark.position_meters);
  if (!(low.x() <= high.x())) low = high = Eigen::Vector2d::Zero();
  low -= Eigen::Vector2d::Constant(5.0);
  high += Eigen::Vector2d::Constant(5.0);
  const Eigen::Vector2d extent = high - low;
  meters_per_pixel = std::max(meters_per_pixel, extent.maxCoeff() / kPngMaxPixels);
  const int width = static_cast<int>(std::ceil(extent.x() / meters_per_pixel));
  const int height = static_cast<int>(std::ceil(extent.y() / meters_per_pixel));
  Canvas canvas(width, height);
  for (int row = 0; row < height; ++row)
    for (int col = 0; col < width; ++col) canvas.Set(col, row, kFreeColor);
  const auto pixel_of = [&](const Eigen::Vector2d& p) {
    return Eigen::Vector2i(static_cast<int>(std::floor((p.x() - low.x()) / meters_per_pixel)),
                           static_cast<int>(std::floor((high.y() - p.y()) / meters_per_pixel)));
  };
  DrawTrajectoryAndLandmarks(canvas, trajectory, landmarks, 1.0 / meters_per_pixel,
                             1 + std::max(width, height) / 2000, limit, pixel_of);
  io::WriteFileAtomically(path, internal::EncodePngRgb8(width, height, canvas.pixels()));
}

void WritePng(const std::string& path, const OccupancyGrid& grid,
              const std::vector<Pose2>& trajectory_map_from_robot,
              const std::vector<PngLandmark>& landmarks, const std::vector<PngSegment>& segments) {
  const PngWindow window = ComputePngWindow(grid, trajectory_map_from_robot);
  const CellBox& cells = window.cells;
  const int s = window.cells_per_pixel;
  Canvas canvas(window.width_pixels, window.height_pixels);
  for (int row = 0; row < window.height_pixels; ++row) {
    const int top_cy = cells.max_cy() - row * s;
    const int bottom_cy = std::max(cells.min_cy, top_cy - s + 1);
    for (int col = 0; col < window.width_pixels; ++col) {
      const int left_cx = cells.min_cx + col * s;
      const int right_cx = std::min(cells.max_cx(), left_cx + s - 1);
      bool occupied = false, free = false;
      for (int cy = bottom_cy; cy <= top_cy && !occupied; ++cy) {
        for (int cx = left_cx; cx <= right_cx; ++cx) {
          const Occupancy occupancy = grid.CellOccupancy(cx, cy);
          if (occupancy == Occupancy::kOccupied) {
            occupied = true;
            break;
          }
          free = free || occupancy == Occupancy::kFree;
        }
      }
      canvas.Set(col, row, occupied ? kOccupiedColor : (free ? kFreeColor : kUnknownColor));
    }
  }

  const int radius = 1 + std::max(window.width_pixels, window.height_pixels) / 2000;
  const double inverse_resolution = 1.0 / grid.resolution_meters();
  const auto pixel_of = [&](const Eigen::Vector2d& p) {
    const double col = (p.x() * inverse_resolution - cells.min_cx) / s;
    const double row = (cells.max_cy() + 1 - p.y() * inverse_resolution) / s;
    return Eigen::Vector2i(static_cast<int>(std::floor(col)), static_cast<int>(std::floor(row)));
  };
  DrawTrajectoryAndLandmarks(canvas, trajectory_map_from_robot, landmarks, inverse_resolution / s,
                             radius, 32767.0 * grid.resolution_meters(), pixel_of, segments);
  io::WriteFileAtomically(
      path, internal::EncodePngRgb8(window.width_pixels, window.height_pixels, canvas.pixels()));
}

}  // namespace raslam::grid
