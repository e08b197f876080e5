#include "raslam/map_io/octomap_bt.hpp"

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
  const std::string path = WriteText("fine.bt", "# Octomap OcTree binary file\nid OcTree\nsize 0\nres 0.0005\ndata\n");
  try {
    ReadBt(path);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 4u);
    EXPECT_NE(std::string(e.what()).find("'res' 0.0005 does not suit the grid options"), std::string::npos) << e.what();
  }
  OccupancyGridOptions invalid;
  invalid.hit_probability = 2.0;
  EXPECT_THROW(ReadBt(path, invalid), std::invalid_argument);
}

TEST(Bt, UnwritableFolderThrowsOutputError) {
  OccupancyGrid grid;
  DemoGrid(grid, 2);
  const std::string missing = MakeTempDir() + "/no/such/folder";
  EXPECT_THROW(WriteBt(grid, missing + "/map.bt"), OutputError);
}

}  // namespace
}  // namespace raslam::map_io
