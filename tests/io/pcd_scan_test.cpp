#include "raslam/io/pcd_scan.hpp"

#include <cstdint>
#include <cstring>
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
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir), std::filesystem::directory_iterator()),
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

// PCL trusts the header: the reader checks it first, naming the line.
void ExpectHeaderError(const std::string& text, std::size_t line, const std::string& words) {
  const std::string path = WriteText("scan.pcd", text);
  try {
    const Points2f read = ReadPcdScan(path);
    ADD_FAILURE() << "no InputError, " << read.size() << " points, for\n" << text;
  } catch (const InputError& error) {
    EXPECT_EQ(error.file(), path);
    EXPECT_EQ(error.line(), line) << error.what();
    EXPECT_THAT(error.message(), HasSubstr(words));
  }
}

// Found by fuzz/pcd_directory_fuzzer.cpp: with SIZE 3 for x, pcl::fromPCLPointCloud2 copied four
// bytes per field and read past the point data (AddressSanitizer: heap-buffer-overflow).
TEST(PcdScanTest, FieldSizesPclWouldMisreadAreInputErrors) {
  ExpectHeaderError("VERSION 0.7\nFIELDS x y z\nSIZE 3 1 1\nWIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 0\n3 4 0\n", 3,
                    "SIZE value '3' is out of range");
  ExpectHeaderError("VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nWIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 0\n3 4 0\n", 7,
                    "no SIZE or no TYPE line");
  ExpectHeaderError("VERSION 0.7\nFIELDS x y z\nSIZE 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n", 3,
                    "SIZE gives 2 values for 3 FIELDS");
  ExpectHeaderError(
      "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F I\nCOUNT 1 0 1\nWIDTH 1\nHEIGHT 1\n"
      "POINTS 1\nDATA ascii\n1 2 3\n",
      5, "COUNT value '0' is out of range");
  const std::string path = WriteText("scan.pcd",
                                     "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE I I I\nCOUNT 1 1 1\nWIDTH 1\nHEIGHT "
                                     "1\nPOINTS 1\nDATA ascii\n1 2 3\n");
  EXPECT_THROW(ReadPcdScan(path), InputError);  // x and y must be floats
}

// Found by fuzz/pcd_directory_fuzzer.cpp: a header with its lines twice made PCL allocate 100 TB
// (AddressSanitizer: allocation-size-too-big).
TEST(PcdScanTest, RepeatedOrMisorderedHeaderLinesAreInputErrors) {
  ExpectHeaderError(
      "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nVERSION 0.7\nFIELDS x y z\nSIZE 2 4 4\nTYPE F F F\n"
      "DATA ascii\n",
      4, "VERSION repeated or out of the PCD header's order");
  ExpectHeaderError("FIELDS x y z\nTYPE F F F\nSIZE 4 4 4\nDATA ascii\n", 3, "SIZE repeated or out of");
}

// Found by fuzz/pcd_directory_fuzzer.cpp: PCL reads on after the DATA line, and binary data that
// started with the bytes of "COLUMNS" was a second FIELDS line to it (AddressSanitizer:
// allocation-size-too-big in PCDReader::read; SIGSEGV there without the fuzzer).
TEST(PcdScanTest, DataThatStartsLikeAHeaderLineIsAnInputError) {
  const std::string header =
      "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\nHEIGHT 1\n"
      "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 1\nDATA binary\n";
  ExpectHeaderError(header + "COLUMNS" + std::string(5, '\0'), 10, "starts with a header line");
  ExpectHeaderError(header + "\n# a comment\nVERSION\nFIELDSxyz" + std::string(3, '\0'), 10,
                    "starts with a header line");
  const Points2f read = ReadPcdScan(WriteText("scan.pcd", header + "XOLUMNS" + std::string(5, '\0')));
  EXPECT_EQ(read.size(), 1u);
  ExpectHeaderError("FIELDS x y z\nSIZE 4 4 4\n  \nTYPE F F F\nDATA ascii\n", 3, "white space");
}

// Found by fuzz/pcd_scan_fuzzer.cpp's round trip: points whose binary data spells a header line
// were written as a file PCL reads wrongly and ReadPcdScan refuses. Such points go out as ASCII.
TEST(PcdScanTest, PointsWhoseBinaryDataSpellsAHeaderLineRoundTripThroughAscii) {
  float spells_data = 0.0f;
  std::memcpy(&spells_data, "DATA", sizeof spells_data);
  const Points2f points{{spells_data, 1.0f / 3.0f}, {-2.5f, 1e-7f}};
  const std::string path = testing::MakeTempDir() + "/scan.pcd";
  WritePcdScan(path, points);
  EXPECT_THAT(ReadText(path), HasSubstr("\nDATA ascii\n"));
  const Points2f read = ReadPcdScan(path);
  ASSERT_EQ(read.size(), points.size());
  for (std::size_t i = 0; i < read.size(); ++i) EXPECT_EQ(read[i], points[i]) << i;
}

// Found by fuzz/pcd_scan_fuzzer.cpp: PCL allocated the 4 GB a header promised for a file of a few
// hundred bytes (libFuzzer: out-of-memory).
TEST(PcdScanTest, HeaderPromisingMorePointsThanItsDataHoldsIsAnInputError) {
  const std::string header =
      "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1000000\nHEIGHT 1\n"
      "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 1000000\n";
  ExpectHeaderError(header + "DATA ascii\n1 2 3\n", 10, "promises 1000000 points, more than the 6 bytes");
  ExpectHeaderError(header + "DATA binary\n" + std::string(24, '\0'), 10, "promises 1000000 points");
  ExpectHeaderError(header + "DATA binary_compressed\n" + std::string(24, '\0'), 10, "promises 1000000 points");
  // The fuzzer's file: twelve points, but the compressed body says it inflates to 4294377616 bytes.
  const std::uint32_t sizes[2] = {8, 4294377616u};
  ExpectHeaderError(
      "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 12\nHEIGHT 1\n"
      "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 12\nDATA binary_compressed\n" +
          std::string(reinterpret_cast<const char*>(sizes), sizeof sizes) + std::string(8, '\0'),
      10, "(8 compressed, 4294377616 uncompressed) do not fit");
}

// Found by fuzz/pcd_scan_fuzzer.cpp: for a header without WIDTH and HEIGHT, which PCL reads as a
// cloud of no points, pcl::fromPCLPointCloud2 took the address of the first point of the empty
// cloud (UBSan in the sanitizer build: reference binding to null pointer).
TEST(PcdScanTest, HeaderWithoutWidthHeightOrPointsReadsAsNoPoints) {
  EXPECT_TRUE(ReadPcdScan(WriteText("scan.pcd", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nDATA ascii\n1 2 0\n")).empty());
}

// x and y as doubles (TYPE F, SIZE 8) are read as they are, not as zeros.
TEST(PcdScanTest, ReadsDoubleCoordinates) {
  const std::string path =
      WriteText("scan.pcd",
                "VERSION 0.7\nFIELDS x y z\nSIZE 8 8 8\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 1\n"
                "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA ascii\n1.5 -2 0\n3 4.25 0\n");
  const Points2f read = ReadPcdScan(path);
  ASSERT_EQ(read.size(), 2u);
  EXPECT_EQ(read[0], Eigen::Vector2f(1.5f, -2.0f));
  EXPECT_EQ(read[1], Eigen::Vector2f(3.0f, 4.25f));
}

TEST(PcdScanTest, WriteIntoMissingDirectoryIsAnOutputError) {
  const std::string dir = testing::MakeTempDir();
  EXPECT_THROW(WritePcdScan(dir + "/missing/scan.pcd", {{1.0f, 2.0f}}), OutputError);
  EXPECT_THROW(WritePcdScan(dir + "/missing/empty.pcd", {}), OutputError);
  EXPECT_TRUE(std::filesystem::is_empty(dir));
}

}  // namespace
}  // namespace raslam::io
