#include "raslam/io/pcd_scan.hpp"

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "raslam/core/errors.hpp"
#include "test_support.hpp"

namespace raslam::io {
namespace {

using ::raslam::testing::ReadText;
using ::raslam::testing::WriteText;

using ::testing::HasSubstr;
using ::testing::StartsWith;

TEST(PcdScanTest, BinaryRoundTrip) {
  const std::string dir = testing::MakeTempDir();
  const std::string path = dir + "/scan.pcd";
  Points2f points;
  for (int i = 0; i < 100; ++i) points.emplace_back(0.25f * i, -1.5f + 0.01f * i);
  WritePcdScan(path, points);
  EXPECT_THAT(ReadText(path), HasSubstr("\nDATA binary\n"));
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir),
                          std::filesystem::directory_iterator()),
            1);  // no temporary left behind
  const Points2f read = ReadPcdScan(path);
  ASSERT_EQ(read.size(), points.size());
  for (std::size_t i = 0; i < read.size(); ++i) EXPECT_EQ(read[i], points[i]) << i;
}

TEST(PcdScanTest, EmptyScanRoundTrip) {
  const std::string path = testing::MakeTempDir() + "/empty.pcd";
  WritePcdScan(path, {});
  EXPECT_THAT(ReadText(path), HasSubstr("POINTS 0\n"));
  EXPECT_TRUE(ReadPcdScan(path).empty());
}

TEST(PcdScanTest, ReadsAnyPointTypeWithXyzAndDropsNonFinitePoints) {
  const std::string path = WriteText("scan.pcd", 
      "# .PCD v0.7 - Point Cloud Data file format\n"
      "VERSION 0.7\n"
      "FIELDS intensity x y z\n"
      "SIZE 4 4 4 4\n"
      "TYPE F F F F\n"
      "COUNT 1 1 1 1\n"
      "WIDTH 3\n"
      "HEIGHT 1\n"
      "VIEWPOINT 0 0 0 1 0 0 0\n"
      "POINTS 3\n"
      "DATA ascii\n"
      "7 1.5 2.5 9\n"
      "8 nan nan nan\n"
      "9 -3 4 0\n");
  const Points2f read = ReadPcdScan(path);
  ASSERT_EQ(read.size(), 2u);
  EXPECT_EQ(read[0], Eigen::Vector2f(1.5f, 2.5f));  // z dropped
  EXPECT_EQ(read[1], Eigen::Vector2f(-3.0f, 4.0f));
}

TEST(PcdScanTest, ReadErrorsAreInputErrors) {
  try {
    ReadPcdScan(testing::MakeTempDir() + "/missing.pcd");
    FAIL() << "no InputError";
  } catch (const InputError& error) {
    EXPECT_EQ(error.line(), 0u);
    EXPECT_THAT(error.message(), StartsWith("cannot open"));
  }
  // PCL 1.13 itself crashes on these two; the reader must reject them first.
  EXPECT_THROW(ReadPcdScan(WriteText("scan.pcd", "this is not a point cloud\n")), InputError);
  std::string garbage(3000, '\0');
  for (std::size_t i = 0; i < garbage.size(); ++i) garbage[i] = static_cast<char>((i * 7919) % 251);
  EXPECT_THROW(ReadPcdScan(WriteText("scan.pcd", garbage)), InputError);
  // A binary PCD cut short.
  const std::string dir = testing::MakeTempDir();
  WritePcdScan(dir + "/whole.pcd", {{1.0f, 2.0f}, {3.0f, 4.0f}, {5.0f, 6.0f}});
  const std::string whole = ReadText(dir + "/whole.pcd");
  EXPECT_THROW(ReadPcdScan(WriteText("scan.pcd", whole.substr(0, whole.size() - 8))), InputError);
  const std::string no_xyz = WriteText("scan.pcd", 
      "VERSION 0.7\nFIELDS a b\nSIZE 4 4\nTYPE F F\nCOUNT 1 1\nWIDTH 1\nHEIGHT 1\n"
      "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 1\nDATA ascii\n1 2\n");
  try {
    ReadPcdScan(no_xyz);
    FAIL() << "no InputError";
  } catch (const InputError& error) {
    EXPECT_THAT(error.message(), HasSubstr("no x, y, z fields"));
  }
}

TEST(PcdScanTest, WriteIntoMissingDirectoryIsAnOutputError) {
  const std::string dir = testing::MakeTempDir();
  EXPECT_THROW(WritePcdScan(dir + "/missing/scan.pcd", {{1.0f, 2.0f}}), OutputError);
  EXPECT_THROW(WritePcdScan(dir + "/missing/empty.pcd", {}), OutputError);
  EXPECT_TRUE(std::filesystem::is_empty(dir));
}

}  // namespace
}  // namespace raslam::io
