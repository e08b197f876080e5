#include "raslam/map_io/map_png.hpp"

#include <gtest/gtest.h>
#include <zlib.h>

#include <algorithm>
#include <array>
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
#include "raslam/sim/world.hpp"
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
  if (uncompress(filtered.data(), &size, reinterpret_cast<const Bytef*>(idat.data()), idat.size()) != Z_OK ||
      size != filtered.size()) {
    return ::testing::AssertionFailure() << "IDAT does not inflate to the image size";
  }
  png->rgb.assign(stride * png->height, 0);
  for (std::size_t y = 0; y < png->height; ++y) {
    const std::uint8_t filter = filtered[y * (stride + 1)];
    if (filter != 0 && filter != 2) return ::testing::AssertionFailure() << "filter " << int(filter);
    for (std::size_t i = 0; i < stride; ++i) {
      const std::uint8_t above = (filter == 2 && y > 0) ? png->rgb[(y - 1) * stride + i] : 0;
      png->rgb[y * stride + i] = static_cast<std::uint8_t>(filtered[y * (stride + 1) + 1 + i] + above);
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
  const PngWindow window = ComputePngWindow(grid, trajectory);
  EXPECT_EQ(window.width_pixels, known.width + 2 * margin);
  EXPECT_EQ(window.height_pixels, known.height + 2 * margin);
  EXPECT_EQ(png.width, static_cast<std::uint32_t>(window.width_pixels));    // the band fits
  EXPECT_GT(png.height, static_cast<std::uint32_t>(window.height_pixels));  // the band below
  EXPECT_EQ(png.bit_depth, 8);
  EXPECT_EQ(png.color_type, 2);
  // A map this small draws a wall one pixel a cell, so every map pixel is its cell's class.
  ASSERT_EQ(PngStyleFor(window.width_pixels, window.height_pixels).wall_radius_pixels, 0);

  // Pixel (col, row) shows cell (known.min_cx - margin + col, known.max_cy() + margin - row).
  int red = 0, checked = 0;
  for (std::uint32_t row = 0; row < static_cast<std::uint32_t>(window.height_pixels); ++row) {
    for (std::uint32_t col = 0; col < png.width; ++col) {
      const std::uint8_t* p = png.Pixel(col, row);
      if (p[0] == 255 && p[1] == 0 && p[2] == 0) {
        ++red;
        continue;
      }
      const Occupancy cell = grid.CellOccupancy(known.min_cx - margin + static_cast<int>(col),
                                                known.max_cy() + margin - static_cast<int>(row));
      const std::uint8_t expected = cell == Occupancy::kFree ? 255 : cell == Occupancy::kOccupied ? 0 : 128;
      ASSERT_TRUE(p[0] == expected && p[1] == expected && p[2] == expected) << "pixel (" << col << ", " << row << ")";
      ++checked;
    }
  }
  EXPECT_GT(checked, 50000);
  EXPECT_GT(red, 100);
  // The trajectory's first and last poses are red.
  for (const Pose2& pose : {trajectory.front(), trajectory.back()}) {
    const Eigen::Vector2i cell = grid.CellOf(pose.translation());
    const std::uint8_t* p = png.Pixel(cell.x() - known.min_cx + margin, known.max_cy() + margin - cell.y());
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
  EXPECT_GT(png.height, static_cast<std::uint32_t>(window.height_pixels));  // the band below
  EXPECT_LE(png.width, 4000u);
  // The walls survive the subsampling: some pixel in the column of each wall is black.
  for (const double x : {-10.5, 4510.5}) {
    const int col = (grid.CellOf({x, 0.0}).x() - window.cells.min_cx) / 2;
    bool black = false;
    for (std::uint32_t row = 0; row < static_cast<std::uint32_t>(window.height_pixels); ++row) {
      const std::uint8_t* p = png.Pixel(col, row);
      black = black || (p[0] == 0 && p[1] == 0 && p[2] == 0);
    }
    EXPECT_TRUE(black) << "wall at x = " << x;
  }
}

TEST(Png, UnwritableFolderThrowsOutputError) {
  OccupancyGrid grid;
  DemoGrid(grid, 2);
  const std::string missing = MakeTempDir() + "/no/such/folder";
  EXPECT_THROW(WritePng(missing + "/map.png", grid, {}), OutputError);
}

// Pixels of `color` in rows [first_row, last_row) of the picture.
int CountColor(const DecodedPng& png, std::uint32_t first_row, std::uint32_t last_row,
               std::array<std::uint8_t, 3> color) {
  int count = 0;
  for (std::uint32_t row = first_row; row < last_row; ++row) {
    for (std::uint32_t col = 0; col < png.width; ++col) {
      const std::uint8_t* p = png.Pixel(col, row);
      count += p[0] == color[0] && p[1] == color[1] && p[2] == color[2];
    }
  }
  return count;
}

constexpr std::array<std::uint8_t, 3> kRed{255, 0, 0}, kGreen{0, 160, 0}, kBlue{0, 90, 255}, kBlack{0, 0, 0};

// Without a grid: a white field around path and landmarks with 5 m of margin, at 0.2 m a pixel,
// and the band under it with the scale bar and a legend of the path and the landmarks.
TEST(Png, TrajectoryPngCoversPathAndLandmarks) {
  const std::string dir = MakeTempDir();
  const std::vector<Pose2> path = {Pose2(0, 0, 0), Pose2(10, 0, 0), Pose2(10, 4, 0)};
  const std::vector<PngLandmark> landmarks = {{Eigen::Vector2d(12.0, -2.0), 0.3}};
  WriteTrajectoryPng(dir + "/map.png", path, landmarks);
  DecodedPng png;
  ASSERT_TRUE(DecodePng(ReadText(dir + "/map.png"), &png));
  EXPECT_EQ(png.width, 110u);  // x from −5 to 17 m, 0.2 m a pixel
  ASSERT_GT(png.height, 80u);  // y from −7 to 9 m, then the band
  EXPECT_GT(CountColor(png, 80, png.height, kRed), 0);
  EXPECT_GT(CountColor(png, 80, png.height, kGreen), 0);
  EXPECT_EQ(CountColor(png, 80, png.height, kBlue), 0);
  EXPECT_THROW(WriteTrajectoryPng(dir + "/bad.png", path, landmarks, 0.0), std::invalid_argument);
}

TEST(Png, ScaleBarIsTheLargestRoundLengthUpToAQuarterOfTheWidth) {
  EXPECT_DOUBLE_EQ(ScaleBarMeters(102.0), 20.0);
  EXPECT_DOUBLE_EQ(ScaleBarMeters(41.0), 10.0);
  EXPECT_DOUBLE_EQ(ScaleBarMeters(40.0), 10.0);
  EXPECT_DOUBLE_EQ(ScaleBarMeters(1000.0), 200.0);
  EXPECT_DOUBLE_EQ(ScaleBarMeters(3.9), 0.5);
  EXPECT_DOUBLE_EQ(ScaleBarMeters(0.001), 0.01);
}

// A 100 m long hall at 5 cm scanned from inside (30 m range, from six poses along y = 4 m), with
// a pavilion: a short wall of no thickness, one cell thick in the grid. Returns the robot's path.
std::vector<Pose2> HundredMeterHall(OccupancyGrid& grid) {
  sim::World world;
  world.walls = {{{-0.5, 0.0}, {-0.5, 20.0}},
                 {{100.5, 0.0}, {100.5, 20.0}},
                 {{-0.5, 0.0}, {100.5, 0.0}},
                 {{-0.5, 20.0}, {100.5, 20.0}},
                 {{50.025, 8.0}, {50.025, 12.0}}};
  LaserScan scan;
  scan.angle_min_radians = -M_PI;
  scan.angle_increment_radians = M_PI / 720.0;
  scan.no_return_range_meters = 80.0;
  std::vector<Pose2> path;
  for (const double x : {5.0, 25.0, 45.0, 55.0, 75.0, 95.0}) {
    path.emplace_back(x, 4.0, 0.0);
    scan.ranges_meters.clear();
    for (int i = 0; i < 1440; ++i) {
      const auto range = world.CastRay({x, 4.0}, -M_PI + i * M_PI / 720.0, 70.0);
      scan.ranges_meters.push_back(range ? static_cast<float>(*range) : 80.0f);
    }
    grid.InsertScan(scan, path.back());
  }
  return path;
}

TEST(Png, AOneCellWallIsDarkAndSeveralPixelsWideOnA100MeterMap) {
  OccupancyGrid grid;
  const std::vector<Pose2> path = HundredMeterHall(grid);
  const Eigen::Vector2i pavilion = grid.CellOf({50.025, 10.0});
  int thickness = 0;
  for (int dx = -10; dx <= 10; ++dx)
    thickness += grid.CellOccupancy(pavilion.x() + dx, pavilion.y()) == Occupancy::kOccupied;
  ASSERT_EQ(thickness, 1) << "the pavilion should be one cell thick";

  const std::string dir = MakeTempDir();
  WritePng(dir + "/map.png", grid, path);
  DecodedPng png;
  ASSERT_TRUE(DecodePng(ReadText(dir + "/map.png"), &png));
  const PngWindow window = ComputePngWindow(grid, path);
  ASSERT_EQ(window.cells_per_pixel, 1);
  ASSERT_GT(window.width_pixels, 2000);  // a screen shows it shrunk by half or more
  const int col = pavilion.x() - window.cells.min_cx, row = window.cells.max_cy() - pavilion.y();
  int dark = 0;  // the pavilion's dark pixels across its row
  for (int dx = -10; dx <= 10; ++dx) {
    const std::uint8_t* p = png.Pixel(col + dx, row);
    dark += p[0] < 64 && p[1] < 64 && p[2] < 64;
  }
  const int wall_radius = PngStyleFor(window.width_pixels, window.height_pixels).wall_radius_pixels;
  EXPECT_GE(wall_radius, 1);
  EXPECT_EQ(dark, 2 * wall_radius + 1);
  const std::uint8_t* centre = png.Pixel(col, row);
  EXPECT_TRUE(centre[0] == 0 && centre[1] == 0 && centre[2] == 0);
}

// The longest run of black pixels in a row of the band is the scale bar, ScaleBarMeters long.
TEST(Png, TheScaleBarIsUnderTheMapAtItsScale) {
  OccupancyGrid grid;
  const std::vector<Pose2> path = HundredMeterHall(grid);
  const std::string dir = MakeTempDir();
  WritePng(dir + "/map.png", grid, path);
  DecodedPng png;
  ASSERT_TRUE(DecodePng(ReadText(dir + "/map.png"), &png));
  const PngWindow window = ComputePngWindow(grid, path);
  const double pixels_per_meter = 1.0 / grid.resolution_meters();
  const double bar_meters = ScaleBarMeters(window.width_pixels / pixels_per_meter);
  EXPECT_DOUBLE_EQ(bar_meters, 20.0);  // about 103 m wide with the margins
  int longest = 0, ink = 0;
  for (std::uint32_t row = window.height_pixels; row < png.height; ++row) {
    int run = 0;
    for (std::uint32_t col = 0; col < png.width; ++col) {
      const std::uint8_t* p = png.Pixel(col, row);
      const bool black = p[0] == 0 && p[1] == 0 && p[2] == 0;
      run = black ? run + 1 : 0;
      longest = std::max(longest, run);
      ink += black;
    }
  }
  EXPECT_EQ(longest, static_cast<int>(std::lround(bar_meters * pixels_per_meter)));
  EXPECT_GT(ink, longest * 2);  // the bar's ticks and the words "20 m" and "path"
}

TEST(Png, TheLegendNamesOnlyWhatIsDrawn) {
  OccupancyGrid grid;
  const std::vector<Pose2> trajectory = DemoGrid(grid, 40);
  const std::vector<PngLandmark> landmark = {{trajectory[10].translation(), 0.2}};
  const std::vector<PngSegment> loop = {{trajectory[0].translation(), trajectory[30].translation()}};
  struct Case {
    std::vector<Pose2> path;
    std::vector<PngLandmark> landmarks;
    std::vector<PngSegment> loops;
  };
  for (const Case& c : {Case{{}, {}, {}}, Case{trajectory, {}, {}}, Case{trajectory, landmark, {}},
                        Case{trajectory, landmark, loop}, Case{{}, landmark, {}}}) {
    const std::string path = MakeTempDir() + "/map.png";
    WritePng(path, grid, c.path, c.landmarks, c.loops);
    DecodedPng png;
    ASSERT_TRUE(DecodePng(ReadText(path), &png));
    const std::uint32_t band = ComputePngWindow(grid, c.path).height_pixels;
    ASSERT_GT(png.height, band);
    EXPECT_EQ(CountColor(png, band, png.height, kRed) > 0, !c.path.empty());
    EXPECT_EQ(CountColor(png, band, png.height, kGreen) > 0, !c.landmarks.empty());
    EXPECT_EQ(CountColor(png, band, png.height, kBlue) > 0, !c.loops.empty());
    EXPECT_GT(CountColor(png, band, png.height, kBlack), 0);  // the scale bar
  }
}

}  // namespace
}  // namespace raslam::map_io
