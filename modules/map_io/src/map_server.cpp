#include "raslam/map_io/map_server.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <system_error>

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

}  // namespace raslam::map_io
