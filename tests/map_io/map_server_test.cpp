#include "raslam/map_io/map_server.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "demo_grid.hpp"
#include "print_occupancy.hpp"
#include "raslam/core/errors.hpp"
#include "test_support.hpp"

namespace raslam::map_io {
namespace {

using grid::CellBox;
using grid::Occupancy;
using grid::OccupancyGrid;
using grid::OccupancyGridOptions;
using raslam::testing::MakeTempDir;
using raslam::testing::ReadText;
using raslam::testing::WriteText;
using testing::DemoGrid;
using testing::FilesIn;

TEST(PgmYaml, RoundTripKeepsCellsOriginAndResolution) {
  OccupancyGrid grid;
  DemoGrid(grid, 40);
  const std::string dir = MakeTempDir();
  WritePgmYaml(grid, dir + "/map.pgm", dir + "/map.yaml");
  EXPECT_EQ(FilesIn(dir), (std::vector<std::string>{"map.pgm", "map.yaml"}));

  const std::string yaml = ReadText(dir + "/map.yaml");
  for (const char* line : {"image: map.pgm\n", "resolution: 0.05\n", "negate: 0\n", "occupied_thresh: 0.65\n",
                           "free_thresh: 0.196\n", "mode: trinary\n"}) {
    EXPECT_NE(yaml.find(line), std::string::npos) << line << " in\n" << yaml;
  }

  const CellBox& known = grid.known_bounds();
  const PgmYamlMap map = ReadPgmYaml(dir + "/map.yaml");
  EXPECT_EQ(map.image_path, dir + "/map.pgm");
  ASSERT_EQ(map.width, known.width);
  ASSERT_EQ(map.height, known.height);
  EXPECT_EQ(map.resolution_meters, 0.05);
  // The YAML keeps 12 significant digits or more: -26.4 for -528 x 0.05 = -26.400000000000002.
  const Eigen::Vector2d corner = grid.CellCorner(known.min_cx, known.min_cy);
  EXPECT_NEAR(map.origin_meters.x(), corner.x(), 1e-9);
  EXPECT_NEAR(map.origin_meters.y(), corner.y(), 1e-9);
  EXPECT_EQ(yaml.find("0000000"), std::string::npos) << yaml;
  EXPECT_EQ(map.origin_yaw_radians, 0.0);
  int counts[3] = {0, 0, 0};
  for (int row = 0; row < map.height; ++row) {
    for (int col = 0; col < map.width; ++col) {
      const Occupancy expected = grid.CellOccupancy(known.min_cx + col, known.min_cy + row);
      ASSERT_EQ(map.At(col, row), expected) << "col " << col << " row " << row;
      ++counts[static_cast<int>(expected)];
    }
  }
  EXPECT_GT(counts[static_cast<int>(Occupancy::kFree)], 10000);
  EXPECT_GT(counts[static_cast<int>(Occupancy::kOccupied)], 500);
  EXPECT_GT(counts[static_cast<int>(Occupancy::kUnknown)], 1000);

  // The raw image, independently of the reader: P5, row 0 at the top (max y), map_saver's values.
  const std::string pgm = ReadText(dir + "/map.pgm");
  const std::string header = "P5\n" + std::to_string(known.width) + " " + std::to_string(known.height) + "\n255\n";
  ASSERT_EQ(pgm.substr(0, header.size()), header);
  ASSERT_EQ(pgm.size(), header.size() + static_cast<std::size_t>(known.width) * known.height);
  for (int row = 0; row < known.height; ++row) {
    for (int col = 0; col < known.width; ++col) {
      const auto pixel = static_cast<std::uint8_t>(pgm[header.size() + row * known.width + col]);
      const Occupancy cell = grid.CellOccupancy(known.min_cx + col, known.max_cy() - row);
      const std::uint8_t expected = cell == Occupancy::kFree       ? kPgmFree
                                    : cell == Occupancy::kOccupied ? kPgmOccupied
                                                                   : kPgmUnknown;
      ASSERT_EQ(pixel, expected) << "row " << row << " col " << col;
    }
  }
}

TEST(PgmYaml, ImageInAnotherFolderIsNamedRelativeToTheYaml) {
  OccupancyGrid grid;
  DemoGrid(grid, 5);
  const std::string dir = MakeTempDir();
  std::filesystem::create_directories(dir + "/maps");
  WritePgmYaml(grid, dir + "/maps/run 1.pgm", dir + "/run.yaml");
  EXPECT_NE(ReadText(dir + "/run.yaml").find("image: \"maps/run 1.pgm\"\n"), std::string::npos);
  const PgmYamlMap map = ReadPgmYaml(dir + "/run.yaml");
  EXPECT_EQ(map.width, grid.known_bounds().width);
}

TEST(PgmYaml, AnEmptyGridIsOneUnknownCell) {
  OccupancyGrid grid;
  const std::string dir = MakeTempDir();
  WritePgmYaml(grid, dir + "/map.pgm", dir + "/map.yaml");
  const PgmYamlMap map = ReadPgmYaml(dir + "/map.yaml");
  ASSERT_EQ(map.cells.size(), 1u);
  EXPECT_EQ(map.cells[0], Occupancy::kUnknown);
  EXPECT_EQ(map.origin_meters, Eigen::Vector2d::Zero());
}

// Writes the YAML (and, when given, the PGM beside it) and returns where ReadPgmYaml failed.
InputError ReadError(const std::string& yaml, const std::string& pgm = "") {
  const std::string yaml_path = WriteText("map.yaml", yaml);
  if (!pgm.empty()) {
    std::ofstream(std::filesystem::path(yaml_path).parent_path() / "map.pgm", std::ios::binary) << pgm;
  }
  try {
    ReadPgmYaml(yaml_path);
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "no InputError for\n" << yaml;
  return InputError("", 0, "");
}

const char kGoodYaml[] = "image: map.pgm\nresolution: 0.05\norigin: [1.5, -2.0, 0.0]\n";
const std::string kGoodPgm = std::string("P5\n2 1\n255\n") + '\xfe' + '\x00';

TEST(PgmYaml, ReadsAValidMapWithCommentsAndQuotes) {
  const std::string yaml_path = WriteText("map.yaml",
                                          "# map\nimage: 'map.pgm'   # the image\nresolution: 0.1\n"
                                          "origin: [ -1.0 , 2.5, 0.0 ]\nnegate: 0\nextra_key: ignored\n");
  std::ofstream(std::filesystem::path(yaml_path).parent_path() / "map.pgm", std::ios::binary)
      << std::string("P5\n# comment\n2 1\n255\n") + '\xfe' + '\x00';
  const PgmYamlMap map = ReadPgmYaml(yaml_path);
  EXPECT_EQ(map.resolution_meters, 0.1);
  EXPECT_EQ(map.origin_meters, Eigen::Vector2d(-1.0, 2.5));
  ASSERT_EQ(map.cells.size(), 2u);
  EXPECT_EQ(map.At(0, 0), Occupancy::kFree);
  EXPECT_EQ(map.At(1, 0), Occupancy::kOccupied);
}

TEST(PgmYaml, MalformedYamlNamesTheFileAndLine) {
  struct Case {
    std::string yaml;
    std::size_t line;
    std::string words;  ///< in the message
  };
  const std::vector<Case> cases = {
      {"image: map.pgm\nresolution: abc\norigin: [0, 0, 0]\n", 2, "resolution: not a finite number: 'abc'"},
      {"image: map.pgm\nresolution: 0.05\norigin: [0, 0]\n", 3, "origin: expected 3 numbers [x, y, yaw]"},
      {"image: map.pgm\n\nresolution: -0.05\norigin: [0, 0, 0]\n", 3, "resolution: must be positive"},
      {"image: map.pgm\nthis: is: not yaml\n", 2, "illegal map value"},  // yaml-cpp's words
      {"image:\nresolution: 0.05\norigin: [0, 0, 0]\n", 1, "image: empty value"},
      {"image: [a.pgm]\nresolution: 0.05\norigin: [0, 0, 0]\n", 1, "image: expected a single value"},
      {"- image\n- map.pgm\n", 1, "expected 'key: value' lines"},
      {"image: map.pgm\nimage: other.pgm\n", 2, "duplicate key 'image'"},
      {"image: map.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nmode: raw\n", 4, "mode: raw is not supported"},
      {"image: map.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: maybe\n", 4, "negate: expected 0 or 1"},
      {"image: map.pgm\norigin: [0, 0, 0]\n", 0, "missing key 'resolution'"},
      {"", 0, "missing key 'image'"},
  };
  for (const Case& c : cases) {
    const InputError e = ReadError(c.yaml, kGoodPgm);
    EXPECT_EQ(e.line(), c.line) << c.yaml << e.what();
    EXPECT_EQ(std::filesystem::path(e.file()).filename(), "map.yaml") << e.what();
    EXPECT_NE(std::string(e.what()).find(c.words), std::string::npos) << e.what();
  }
}

TEST(PgmYaml, MalformedPgmNamesTheFileAndLine) {
  struct Case {
    std::string pgm;
    std::size_t line;
  };
  const std::vector<Case> cases = {
      {std::string("P6\n2 1\n255\n") + "\xfe\x00\x00\x00\x00\x00", 1},
      {"P5\n# comment\n2 x\n255\n\xfe\x00", 3},
      {"P5\n2 1\n65535\n\xfe\x00\x00\x00", 3},
      {std::string("P5\n2 1\n255\n") + '\xfe', 0},  // one pixel short
      {"P5\n2 1\n", 3},                             // header ends early
  };
  for (const Case& c : cases) {
    const InputError e = ReadError(kGoodYaml, c.pgm);
    EXPECT_EQ(e.line(), c.line) << e.what();
    EXPECT_EQ(std::filesystem::path(e.file()).filename(), "map.pgm") << e.what();
  }
  const InputError missing = ReadError(kGoodYaml);
  EXPECT_EQ(missing.line(), 0u);
  EXPECT_EQ(std::filesystem::path(missing.file()).filename(), "map.pgm");
}

TEST(PgmYaml, UnwritableFolderThrowsOutputError) {
  OccupancyGrid grid;
  DemoGrid(grid, 2);
  const std::string missing = MakeTempDir() + "/no/such/folder";
  EXPECT_THROW(WritePgmYaml(grid, missing + "/map.pgm", missing + "/map.yaml"), OutputError);
}

}  // namespace
}  // namespace raslam::map_io
