#include "raslam/map_io/map_server.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "raslam/core/errors.hpp"
#include "raslam/io/atomic_file.hpp"

namespace raslam::map_io {

using grid::CellBox;
using grid::Occupancy;
using grid::OccupancyGrid;

namespace {

// The shortest decimal that reads back within 1e-12 (relative) of `value`: -26.4, not the exact
// -26.400000000000002 that -528 x 0.05 is. Independent of the locale.
std::string FormatNumber(double value) {
  char buffer[64];
  for (int precision = 1; precision <= 17; ++precision) {
    const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value, std::chars_format::general, precision);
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
// YAML reading (yaml-cpp): the flat "key: value" mapping map_server files hold.

// A value of map.yaml and where it is: errors name the file and the value's line (the key's line
// for an empty value, which yaml-cpp places on the line after).
class YamlValue {
 public:
  YamlValue(const std::string& file, const std::string& key, const YAML::Node& value, std::size_t key_line)
      : file_(file),
        key_(key),
        value_(value),
        line_(value.IsNull() || value.Mark().line < 0 ? key_line : static_cast<std::size_t>(value.Mark().line + 1)) {}

  [[noreturn]] void Fail(const std::string& message) const { throw InputError(file_, line_, key_ + ": " + message); }

  // The scalar's text; a list, a mapping or no value is an error.
  std::string Text() const {
    if (value_.IsNull()) Fail("empty value");
    if (!value_.IsScalar()) Fail("expected a single value, not a list or a mapping");
    return value_.Scalar();
  }

  double Number() const { return NumberIn(value_); }

  // Exactly `count` numbers in a list: [x, y, yaw].
  std::vector<double> Numbers(std::size_t count, const std::string& layout) const {
    if (!value_.IsSequence() || value_.size() != count)
      Fail("expected " + std::to_string(count) + " numbers " + layout);
    std::vector<double> numbers;
    for (const YAML::Node& item : value_) numbers.push_back(NumberIn(item));
    return numbers;
  }

  std::string String() const {
    const std::string text = Text();
    if (text.empty()) Fail("empty value");
    return text;
  }

 private:
  double NumberIn(const YAML::Node& node) const {
    const std::string text = node.IsScalar() ? node.Scalar() : std::string();
    double value = 0.0;
    const char* end = text.data() + text.size();
    const auto result = std::from_chars(text.data(), end, value);
    if (text.empty() || result.ec != std::errc() || result.ptr != end || !std::isfinite(value))
      Fail("not a finite number: '" + text + "'");
    return value;
  }

  const std::string& file_;
  const std::string& key_;
  const YAML::Node value_;  // a handle into the document
  std::size_t line_;
};

// One key of map.yaml into `map` (the image name into `image`); keys map_server does not know are
// ignored.
void ReadKey(const std::string& key, const YamlValue& value, PgmYamlMap* map, std::string* image) {
  if (key == "image") {
    *image = value.String();
  } else if (key == "resolution") {
    map->resolution_meters = value.Number();
    if (!(map->resolution_meters > 0.0)) value.Fail("must be positive");
  } else if (key == "origin") {
    const std::vector<double> origin = value.Numbers(3, "[x, y, yaw]");
    map->origin_meters = {origin[0], origin[1]};
    map->origin_yaw_radians = origin[2];
  } else if (key == "occupied_thresh" || key == "free_thresh") {
    const double threshold = value.Number();
    if (threshold < 0.0 || threshold > 1.0) value.Fail("must be in [0, 1]");
    (key == "occupied_thresh" ? map->occupied_thresh : map->free_thresh) = threshold;
  } else if (key == "negate") {
    const std::string text = value.Text();
    if (text != "0" && text != "1" && text != "false" && text != "true")
      value.Fail("expected 0 or 1, got '" + text + "'");
    map->negate = text == "1" || text == "true";
  } else if (key == "mode") {
    map->mode = value.String();
    if (map->mode == "raw") value.Fail("raw is not supported");
    if (map->mode != "trinary" && map->mode != "scale")
      value.Fail("expected trinary or scale, got '" + map->mode + "'");
  }
}

// The document of map.yaml: a mapping, or null for an empty file. Throws InputError with the file
// and the line yaml-cpp reports.
YAML::Node LoadYaml(const std::string& yaml_path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(yaml_path);
  } catch (const YAML::BadFile&) {
    throw InputError(yaml_path, 0, "cannot read the file");
  } catch (const YAML::Exception& e) {
    throw InputError(yaml_path, e.mark.line >= 0 ? static_cast<std::size_t>(e.mark.line + 1) : 0, e.msg);
  }
  if (!root.IsNull() && !root.IsMap()) {
    throw InputError(yaml_path, static_cast<std::size_t>(std::max(0, root.Mark().line + 1)),
                     "expected 'key: value' lines");
  }
  return root;
}

void ParseYaml(const std::string& yaml_path, PgmYamlMap* map) {
  const YAML::Node root = LoadYaml(yaml_path);
  std::map<std::string, std::size_t> seen;  // key -> its line
  std::string image;
  for (const auto& entry : root) {
    const std::size_t line = static_cast<std::size_t>(std::max(0, entry.first.Mark().line + 1));
    if (!entry.first.IsScalar()) throw InputError(yaml_path, line, "a key that is not a name");
    const std::string key = entry.first.Scalar();
    if (!seen.emplace(key, line).second) throw InputError(yaml_path, line, "duplicate key '" + key + "'");
    ReadKey(key, YamlValue(yaml_path, key, entry.second, line), map, &image);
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
  map->image_path =
      image_path.is_absolute() ? image_path.string() : (fs::path(yaml_path).parent_path() / image_path).string();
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
    while (pos_ < data_.size() && !std::isspace(static_cast<unsigned char>(data_[pos_])) && data_[pos_] != '#') {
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
      Fail(std::string(what) + ": expected an integer in [1, " + std::to_string(max_value) + "], got '" + token + "'");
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
  [[noreturn]] void Fail(const std::string& message) const { throw InputError(path_, line_, message); }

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
  const std::size_t count = static_cast<std::size_t>(map->width) * static_cast<std::size_t>(map->height);
  if (data.size() - start < count) {
    throw InputError(
        path, 0,
        "pixel data: expected " + std::to_string(count) + " bytes, found " + std::to_string(data.size() - start));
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

}  // namespace

void WritePgmYaml(const OccupancyGrid& grid, const std::string& pgm_path, const std::string& yaml_path) {
  const CellBox box = ExportBox(grid);
  std::string pgm = "P5\n" + std::to_string(box.width) + " " + std::to_string(box.height) + "\n255\n";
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

}  // namespace raslam::map_io
