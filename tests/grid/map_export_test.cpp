#include "raslam/grid/map_export.hpp"

#include <gtest/gtest.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "print_occupancy.hpp"
#include "raslam/core/errors.hpp"
#include "raslam/sim/simulator.hpp"
#include "raslam/sim/world.hpp"
#include "test_support.hpp"

namespace raslam::grid {
namespace {

using testing::MakeTempDir;
using testing::ReadText;
using testing::WriteText;

// The first `frames` scans of the demo run inserted at their true poses; returns the poses.
std::vector<Pose2> DemoGrid(OccupancyGrid& grid, int frames) {
  sim::Simulator simulator(sim::MakeDemoWorld(), sim::MakeDemoPath());
  std::vector<Pose2> poses;
  Frame frame;
  for (int i = 0; i < frames && simulator.Next(frame); ++i) {
    poses.push_back(simulator.ground_truth().back().pose);
    grid.InsertScan(frame.scan, poses.back() * frame.robot_from_laser);
  }
  return poses;
}

std::vector<std::string> FilesIn(const std::string& dir) {
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(dir)) {
    if (entry.is_regular_file()) {
      names.push_back(std::filesystem::relative(entry.path(), dir).generic_string());
    }
  }
  std::sort(names.begin(), names.end());
  return names;
}

TEST(PgmYaml, RoundTripKeepsCellsOriginAndResolution) {
  OccupancyGrid grid;
  DemoGrid(grid, 40);
  const std::string dir = MakeTempDir();
  WritePgmYaml(grid, dir + "/map.pgm", dir + "/map.yaml");
  EXPECT_EQ(FilesIn(dir), (std::vector<std::string>{"map.pgm", "map.yaml"}));

  const std::string yaml = ReadText(dir + "/map.yaml");
  for (const char* line : {"image: map.pgm\n", "resolution: 0.05\n", "negate: 0\n",
                           "occupied_thresh: 0.65\n", "free_thresh: 0.196\n", "mode: trinary\n"}) {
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
  const std::string header =
      "P5\n" + std::to_string(known.width) + " " + std::to_string(known.height) + "\n255\n";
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
    std::ofstream(std::filesystem::path(yaml_path).parent_path() / "map.pgm", std::ios::binary)
        << pgm;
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
  const std::string yaml_path =
      WriteText("map.yaml",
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
  };
  const std::vector<Case> cases = {
      {"image: map.pgm\nresolution: abc\norigin: [0, 0, 0]\n", 2},
      {"image: map.pgm\nresolution: 0.05\norigin: [0, 0]\n", 3},
      {"image: map.pgm\n\nresolution: -0.05\norigin: [0, 0, 0]\n", 3},
      {"image: map.pgm\nthis is not yaml\n", 2},
      {"image: map.pgm\nimage: other.pgm\n", 2},
      {"image: map.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nmode: raw\n", 4},
      {"image: map.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: maybe\n", 4},
      {"image: map.pgm\norigin: [0, 0, 0]\n", 0},  // resolution missing
  };
  for (const Case& c : cases) {
    const InputError e = ReadError(c.yaml, kGoodPgm);
    EXPECT_EQ(e.line(), c.line) << c.yaml << e.what();
    EXPECT_EQ(std::filesystem::path(e.file()).filename(), "map.yaml") << e.what();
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

std::size_t OccupiedLeaves(const octomap::OcTree& tree) {
  std::size_t count = 0;
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    count += tree.isNodeOccupied(*it) ? 1 : 0;
  }
  return count;
}

TEST(Bt, ReadsBackWithTheSameOccupiedLeaves) {
  OccupancyGrid grid;
  DemoGrid(grid, 40);
  const std::string dir = MakeTempDir();
  WriteBt(grid, dir + "/map.bt");
  EXPECT_EQ(FilesIn(dir), std::vector<std::string>{"map.bt"});
  EXPECT_EQ(ReadText(dir + "/map.bt").rfind("# Octomap OcTree binary file", 0), 0u);

  octomap::OcTree back(dir + "/map.bt");
  EXPECT_EQ(back.getResolution(), 0.05);
  const std::size_t occupied = OccupiedLeaves(grid.tree());
  EXPECT_GT(occupied, 500u);
  EXPECT_EQ(occupied, grid.occupied_cells());
  EXPECT_EQ(OccupiedLeaves(back), occupied);
  EXPECT_EQ(back.getNumLeafNodes(), grid.tree().getNumLeafNodes());
  // Leaf by leaf: the same cells occupied.
  for (auto it = grid.tree().begin_leafs(), end = grid.tree().end_leafs(); it != end; ++it) {
    const octomap::OcTreeNode* other = back.search(it.getKey());
    ASSERT_NE(other, nullptr);
    ASSERT_EQ(back.isNodeOccupied(other), grid.tree().isNodeOccupied(*it));
  }
}

TEST(Bt, ReadBtRestoresTheOccupiedCellsAndTheDistanceField) {
  OccupancyGrid grid;
  DemoGrid(grid, 60);
  const std::string dir = MakeTempDir();
  WriteBt(grid, dir + "/map.bt");
  const OccupancyGrid back = ReadBt(dir + "/map.bt");
  EXPECT_EQ(back.resolution_meters(), grid.resolution_meters());
  EXPECT_EQ(back.occupied_cells(), grid.occupied_cells());
  const CellBox box = grid.known_bounds();
  std::size_t occupied = 0, free_or_undecided = 0, unknown = 0;
  for (int cy = box.min_cy; cy <= box.max_cy(); ++cy) {
    for (int cx = box.min_cx; cx <= box.max_cx(); ++cx) {
      const Occupancy was = grid.CellOccupancy(cx, cy), is = back.CellOccupancy(cx, cy);
      ASSERT_EQ(back.Observed(cx, cy), grid.Observed(cx, cy)) << cx << ", " << cy;
      if (was == Occupancy::kOccupied) {
        ASSERT_EQ(is, Occupancy::kOccupied) << cx << ", " << cy;
        ++occupied;
      } else if (grid.Observed(cx, cy)) {  // OctoMap writes an undecided cell as free
        ASSERT_EQ(is, Occupancy::kFree) << cx << ", " << cy;
        ++free_or_undecided;
      } else {
        ASSERT_EQ(is, Occupancy::kUnknown) << cx << ", " << cy;
        ++unknown;
      }
      const Eigen::Vector2d center = grid.CellCenter(cx, cy);
      ASSERT_EQ(back.DistanceToObstacleMeters(center), grid.DistanceToObstacleMeters(center)) << cx << ", " << cy;
    }
  }
  std::printf("  %zu occupied, %zu free or undecided, %zu unknown cells compared\n", occupied, free_or_undecided,
              unknown);
  EXPECT_GT(occupied, 500u);
  EXPECT_GT(free_or_undecided, 10000u);
  EXPECT_EQ(back.known_bounds().min_cx, box.min_cx);
  EXPECT_EQ(back.known_bounds().max_cy(), box.max_cy());
}

TEST(Bt, ReadBtOfAnEmptyGridIsEmpty) {
  const std::string dir = MakeTempDir();
  WriteBt(OccupancyGrid(), dir + "/map.bt");
  const OccupancyGrid back = ReadBt(dir + "/map.bt");
  EXPECT_TRUE(back.known_bounds().empty());
  EXPECT_EQ(back.occupied_cells(), 0u);
}

TEST(Bt, ReadBtRefusesBadFilesNamingThem) {
  OccupancyGrid grid;
  DemoGrid(grid, 5);
  const std::string dir = MakeTempDir();
  WriteBt(grid, dir + "/map.bt");
  const std::string bytes = ReadText(dir + "/map.bt");
  const auto expect_error = [](const std::string& path, const std::string& words) {
    try {
      ReadBt(path);
      ADD_FAILURE() << "no error for " << path;
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), path);
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  };
  expect_error(dir + "/missing.bt", "cannot open");
  expect_error(WriteText("not.bt", "P5\n2 2\n255\n...."), "not an OctoMap binary file");
  expect_error(WriteText("truncated.bt", bytes.substr(0, bytes.size() / 2)), "ends early");
  std::string other_type = bytes;
  other_type.replace(other_type.find("id OcTree"), 9, "id ColorOcTree");
  expect_error(WriteText("color.bt", other_type), "tree type");
  std::string bad_res = bytes;
  bad_res.replace(bad_res.find("res "), 4, "res -");
  expect_error(WriteText("res.bt", bad_res), "'res'");
}

// Found by fuzz/bt_fuzzer.cpp: WriteBt wrote the resolution with six digits, so a map of
// resolution 0.0058888888888888 (or 1/30 m) read back on a slightly different lattice.
TEST(Bt, ResolutionReadsBackExactly) {
  OccupancyGridOptions options;
  options.resolution_meters = 1.0 / 30.0;
  OccupancyGrid grid(options);
  DemoGrid(grid, 5);
  const std::string path = MakeTempDir() + "/map.bt";
  WriteBt(grid, path);
  const OccupancyGrid back = ReadBt(path);
  EXPECT_EQ(back.resolution_meters(), grid.resolution_meters());
  EXPECT_EQ(back.occupied_cells(), grid.occupied_cells());
  EXPECT_EQ(back.known_bounds().min_cx, grid.known_bounds().min_cx);
  EXPECT_EQ(back.known_bounds().width, grid.known_bounds().width);
}

// Found by fuzz/bt_fuzzer.cpp: a resolution the grid options cannot take ('res 0.0005': 30 m of
// range would leave the key range) escaped ReadBt as the options' std::invalid_argument.
TEST(Bt, ResolutionTheOptionsCannotTakeIsAnInputErrorOnItsLine) {
  const std::string path = WriteText("fine.bt",
                                     "# Octomap OcTree binary file\nid OcTree\nsize 0\nres 0.0005\ndata\n");
  try {
    ReadBt(path);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 4u);
    EXPECT_NE(std::string(e.what()).find("'res' 0.0005 does not suit the grid options"), std::string::npos)
        << e.what();
  }
  OccupancyGridOptions invalid;
  invalid.hit_probability = 2.0;
  EXPECT_THROW(ReadBt(path, invalid), std::invalid_argument);
}

// A PNG read back: every chunk's CRC checked, IDAT inflated and unfiltered (types 0 and 2).
struct DecodedPng {
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  int bit_depth = 0;
  int color_type = 0;
  std::vector<std::uint8_t> rgb;

  const std::uint8_t* Pixel(int x, int y) const { return &rgb[(y * width + x) * 3]; }
};

std::uint32_t BigEndian32(const std::string& bytes, std::size_t at) {
  return (static_cast<std::uint32_t>(static_cast<std::uint8_t>(bytes[at])) << 24) |
         (static_cast<std::uint32_t>(static_cast<std::uint8_t>(bytes[at + 1])) << 16) |
         (static_cast<std::uint32_t>(static_cast<std::uint8_t>(bytes[at + 2])) << 8) |
         static_cast<std::uint32_t>(static_cast<std::uint8_t>(bytes[at + 3]));
}

::testing::AssertionResult DecodePng(const std::string& bytes, DecodedPng* png) {
  if (bytes.compare(0, 8, std::string("\x89PNG\r\n\x1a\n", 8)) != 0) {
    return ::testing::AssertionFailure() << "bad signature";
  }
  std::string idat;
  std::vector<std::string> types;
  for (std::size_t at = 8; at + 12 <= bytes.size();) {
    const std::uint32_t length = BigEndian32(bytes, at);
    const std::string type = bytes.substr(at + 4, 4);
    const std::string data = bytes.substr(at + 8, length);
    const uLong crc = crc32(0L, reinterpret_cast<const Bytef*>(bytes.data() + at + 4), 4 + length);
    if (crc != BigEndian32(bytes, at + 8 + length)) {
      return ::testing::AssertionFailure() << "bad CRC in " << type;
    }
    types.push_back(type);
    if (type == "IHDR") {
      if (length != 13) return ::testing::AssertionFailure() << "IHDR length " << length;
      png->width = BigEndian32(data, 0);
      png->height = BigEndian32(data, 4);
      png->bit_depth = data[8];
      png->color_type = data[9];
    } else if (type == "IDAT") {
      idat += data;
    }
    at += 12 + length;
  }
  if (types.empty() || types.front() != "IHDR" || types.back() != "IEND") {
    return ::testing::AssertionFailure() << "chunks not IHDR ... IEND";
  }
  const std::size_t stride = png->width * 3;
  std::vector<std::uint8_t> filtered((stride + 1) * png->height);
  uLongf size = filtered.size();
  if (uncompress(filtered.data(), &size, reinterpret_cast<const Bytef*>(idat.data()),
                 idat.size()) != Z_OK ||
      size != filtered.size()) {
    return ::testing::AssertionFailure() << "IDAT does not inflate to the image size";
  }
  png->rgb.assign(stride * png->height, 0);
  for (std::size_t y = 0; y < png->height; ++y) {
    const std::uint8_t filter = filtered[y * (stride + 1)];
    if (filter != 0 && filter != 2)
      return ::testing::AssertionFailure() << "filter " << int(filter);
    for (std::size_t i = 0; i < stride; ++i) {
      const std::uint8_t above = (filter == 2 && y > 0) ? png->rgb[(y - 1) * stride + i] : 0;
      png->rgb[y * stride + i] =
          static_cast<std::uint8_t>(filtered[y * (stride + 1) + 1 + i] + above);
    }
  }
  return ::testing::AssertionSuccess();
}

TEST(Png, HasTheSignatureIhdrAndPixelsExpected) {
  OccupancyGrid grid;
  const std::vector<Pose2> trajectory = DemoGrid(grid, 40);
  const std::string dir = MakeTempDir();
  WritePng(dir + "/map.png", grid, trajectory);
  EXPECT_EQ(FilesIn(dir), std::vector<std::string>{"map.png"});

  DecodedPng png;
  ASSERT_TRUE(DecodePng(ReadText(dir + "/map.png"), &png));
  const CellBox& known = grid.known_bounds();
  const int margin = 20;  // 1 m at 5 cm
  EXPECT_EQ(png.width, static_cast<std::uint32_t>(known.width + 2 * margin));
  EXPECT_EQ(png.height, static_cast<std::uint32_t>(known.height + 2 * margin));
  EXPECT_EQ(png.bit_depth, 8);
  EXPECT_EQ(png.color_type, 2);

  // Pixel (col, row) shows cell (known.min_cx - margin + col, known.max_cy() + margin - row).
  int red = 0, checked = 0;
  for (std::uint32_t row = 0; row < png.height; ++row) {
    for (std::uint32_t col = 0; col < png.width; ++col) {
      const std::uint8_t* p = png.Pixel(col, row);
      if (p[0] == 255 && p[1] == 0 && p[2] == 0) {
        ++red;
        continue;
      }
      const Occupancy cell = grid.CellOccupancy(known.min_cx - margin + static_cast<int>(col),
                                                known.max_cy() + margin - static_cast<int>(row));
      const std::uint8_t expected = cell == Occupancy::kFree       ? 255
                                    : cell == Occupancy::kOccupied ? 0
                                                                   : 128;
      ASSERT_TRUE(p[0] == expected && p[1] == expected && p[2] == expected)
          << "pixel (" << col << ", " << row << ")";
      ++checked;
    }
  }
  EXPECT_GT(checked, 50000);
  EXPECT_GT(red, 100);
  // The trajectory's first and last poses are red.
  for (const Pose2& pose : {trajectory.front(), trajectory.back()}) {
    const Eigen::Vector2i cell = grid.CellOf(pose.translation());
    const std::uint8_t* p =
        png.Pixel(cell.x() - known.min_cx + margin, known.max_cy() + margin - cell.y());
    EXPECT_TRUE(p[0] == 255 && p[1] == 0 && p[2] == 0);
  }
}

TEST(Png, LargeMapsAreSubsampledToAtMost4000Pixels) {
  OccupancyGridOptions options;
  options.resolution_meters = 1.0;
  options.likelihood_max_distance_meters = 2.0;
  OccupancyGrid grid(options);
  sim::World world;
  world.walls = {{{-10.5, -10.0}, {-10.5, 10.0}}, {{4510.5, -10.0}, {4510.5, 10.0}}};
  LaserScan scan;
  scan.angle_min_radians = -M_PI;
  scan.angle_increment_radians = M_PI / 90.0;
  scan.no_return_range_meters = 50.0;
  for (const double x : {0.5, 4500.5}) {
    scan.ranges_meters.clear();
    for (int i = 0; i < 180; ++i) {
      const auto range = world.CastRay({x, 0.5}, -M_PI + i * M_PI / 90.0, 30.0);
      scan.ranges_meters.push_back(range ? static_cast<float>(*range) : 50.0f);
    }
    grid.InsertScan(scan, Pose2(x, 0.5, 0.0));
  }
  const std::vector<Pose2> trajectory = {Pose2(0.5, 0.5, 0.0), Pose2(4500.5, 0.5, 0.0)};
  const PngWindow window = ComputePngWindow(grid, trajectory);
  const CellBox& known = grid.known_bounds();
  ASSERT_GT(known.width, 4000);
  const int margin = 2;  // 1 m at 1 m, but at least 2 cells
  EXPECT_EQ(window.cells_per_pixel, 2);
  EXPECT_EQ(window.width_pixels, (known.width + 2 * margin + 1) / 2);
  EXPECT_EQ(window.height_pixels, (known.height + 2 * margin + 1) / 2);

  const std::string dir = MakeTempDir();
  WritePng(dir + "/big.png", grid, trajectory);
  DecodedPng png;
  ASSERT_TRUE(DecodePng(ReadText(dir + "/big.png"), &png));
  EXPECT_EQ(png.width, static_cast<std::uint32_t>(window.width_pixels));
  EXPECT_EQ(png.height, static_cast<std::uint32_t>(window.height_pixels));
  EXPECT_LE(png.width, 4000u);
  // The walls survive the subsampling: some pixel in the column of each wall is black.
  for (const double x : {-10.5, 4510.5}) {
    const int col = (grid.CellOf({x, 0.0}).x() - window.cells.min_cx) / 2;
    bool black = false;
    for (std::uint32_t row = 0; row < png.height; ++row) {
      const std::uint8_t* p = png.Pixel(col, row);
      black = black || (p[0] == 0 && p[1] == 0 && p[2] == 0);
    }
    EXPECT_TRUE(black) << "wall at x = " << x;
  }
}

TEST(Exports, UnwritableFolderThrowsOutputError) {
  OccupancyGrid grid;
  DemoGrid(grid, 2);
  const std::string missing = MakeTempDir() + "/no/such/folder";
  EXPECT_THROW(WriteBt(grid, missing + "/map.bt"), OutputError);
  EXPECT_THROW(WritePng(missing + "/map.png", grid, {}), OutputError);
  EXPECT_THROW(WritePgmYaml(grid, missing + "/map.pgm", missing + "/map.yaml"), OutputError);
}

// Without a grid: a white field around path and landmarks with 5 m of margin, at 0.2 m a pixel.
TEST(MapExport, TrajectoryPngCoversPathAndLandmarks) {
  const std::string dir = testing::MakeTempDir();
  const std::vector<Pose2> path = {Pose2(0, 0, 0), Pose2(10, 0, 0), Pose2(10, 4, 0)};
  const std::vector<PngLandmark> landmarks = {{Eigen::Vector2d(12.0, -2.0), 0.3}};
  WriteTrajectoryPng(dir + "/map.png", path, landmarks);
  const std::string png = ReadText(dir + "/map.png");
  ASSERT_GT(png.size(), 33u);
  EXPECT_EQ(png.substr(1, 3), "PNG");
  const auto be32 = [&](std::size_t at) {
    return (static_cast<unsigned>(static_cast<unsigned char>(png[at])) << 24) |
           (static_cast<unsigned>(static_cast<unsigned char>(png[at + 1])) << 16) |
           (static_cast<unsigned>(static_cast<unsigned char>(png[at + 2])) << 8) |
           static_cast<unsigned>(static_cast<unsigned char>(png[at + 3]));
  };
  EXPECT_EQ(be32(16), 110u);  // x from −5 to 17 m, 0.2 m a pixel
  EXPECT_EQ(be32(20), 80u);   // y from −7 to 9 m
  EXPECT_THROW(WriteTrajectoryPng(dir + "/bad.png", path, landmarks, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace raslam::grid
