#include "raslam/io/pcd_directory_reader.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "raslam/core/errors.hpp"
#include "raslam/io/pcd_scan.hpp"
#include "test_support.hpp"

namespace raslam::io {
namespace {

using ::testing::HasSubstr;

constexpr double kDegree = M_PI / 180.0;

// A FLASER-like scan: 180 beams of 1° from -90°, ranges 2 ... 11 m, every 7th beam a no-return.
LaserScan RegularScan() {
  LaserScan scan;
  scan.angle_min_radians = -M_PI / 2.0;
  scan.angle_increment_radians = kDegree;
  scan.no_return_range_meters = 50.0;
  for (int i = 0; i < 180; ++i) {
    const bool no_return = i % 7 == 3;
    scan.ranges_meters.push_back(no_return ? 50.0f : static_cast<float>(2.0 + 5.0 * (1.0 + std::sin(0.1 * i))));
  }
  return scan;
}

// The returns of a scan as points in the laser frame, as a converter writes them.
Points2f ToPoints(const LaserScan& scan) {
  Points2f points;
  for (std::size_t i = 0; i < scan.ranges_meters.size(); ++i) {
    const double range = scan.ranges_meters[i];
    if (range >= scan.no_return_range_meters) continue;
    const double angle = scan.angle_min_radians + static_cast<double>(i) * scan.angle_increment_radians;
    points.emplace_back(static_cast<float>(range * std::cos(angle)), static_cast<float>(range * std::sin(angle)));
  }
  return points;
}

Points2f PointsAt(const std::vector<std::pair<double, double>>& range_bearing) {
  Points2f points;
  for (const auto& [range, bearing] : range_bearing)
    points.emplace_back(static_cast<float>(range * std::cos(bearing)), static_cast<float>(range * std::sin(bearing)));
  return points;
}

void WriteFile(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

// Checks that `call` throws an InputError about `file` at `line` whose message contains `text`.
void ExpectInputError(const std::function<void()>& call, const std::string& file, std::size_t line,
                      const std::string& text) {
  try {
    call();
    ADD_FAILURE() << "no InputError (expected " << file << ":" << line << ": ..." << text << ")";
  } catch (const InputError& error) {
    EXPECT_EQ(error.file(), file) << error.what();
    EXPECT_EQ(error.line(), line) << error.what();
    EXPECT_THAT(error.message(), HasSubstr(text)) << error.what();
  }
}

std::vector<Frame> ReadAll(PcdDirectoryReader& reader) {
  std::vector<Frame> frames;
  Frame frame;
  while (reader.Next(frame)) frames.push_back(frame);
  return frames;
}

// --- PointsToLaserScan ---

TEST(PointsToLaserScanTest, RegularScanWithMissingBeamsIsReproduced) {
  const LaserScan original = RegularScan();
  const LaserScan scan = PointsToLaserScan(ToPoints(original));
  ASSERT_EQ(scan.ranges_meters.size(), original.ranges_meters.size());
  EXPECT_NEAR(scan.angle_min_radians, original.angle_min_radians, 1e-6);
  EXPECT_NEAR(scan.angle_increment_radians, original.angle_increment_radians, 1e-8);
  EXPECT_EQ(scan.no_return_range_meters, PcdDirectoryReaderOptions().no_return_range_meters);
  for (std::size_t i = 0; i < scan.ranges_meters.size(); ++i) {
    if (original.ranges_meters[i] >= original.no_return_range_meters) {
      EXPECT_EQ(scan.ranges_meters[i], static_cast<float>(scan.no_return_range_meters)) << "beam " << i;
    } else {
      EXPECT_NEAR(scan.ranges_meters[i], original.ranges_meters[i], 1e-5) << "beam " << i;
    }
  }
}

TEST(PointsToLaserScanTest, HalfDegreeScanOfPointsInAnyOrderIsReproduced) {
  std::vector<std::pair<double, double>> range_bearing;
  for (int i = 360; i >= 0; --i) range_bearing.emplace_back(3.0 + 0.01 * i, -M_PI / 2.0 + i * 0.5 * kDegree);
  const LaserScan scan = PointsToLaserScan(PointsAt(range_bearing));
  ASSERT_EQ(scan.ranges_meters.size(), 361u);
  EXPECT_NEAR(scan.angle_min_radians, -M_PI / 2.0, 1e-6);
  EXPECT_NEAR(scan.angle_increment_radians, 0.5 * kDegree, 1e-8);
  EXPECT_NEAR(scan.ranges_meters[0], 3.0, 1e-5);
  EXPECT_NEAR(scan.ranges_meters[360], 6.6, 1e-5);
}

TEST(PointsToLaserScanTest, ScanLookingBackwardsStartsAfterTheWidestGap) {
  // 91 beams from 135° through 180° to 225° (-135°): the bearings straddle ±π.
  std::vector<std::pair<double, double>> range_bearing;
  for (int i = 0; i <= 90; ++i) range_bearing.emplace_back(4.0, (135.0 + i) * kDegree);
  const LaserScan scan = PointsToLaserScan(PointsAt(range_bearing));
  ASSERT_EQ(scan.ranges_meters.size(), 91u);
  EXPECT_NEAR(scan.angle_min_radians, 135.0 * kDegree, 1e-6);
  EXPECT_NEAR(scan.angle_increment_radians, kDegree, 1e-8);
  for (const float range : scan.ranges_meters) EXPECT_NEAR(range, 4.0, 1e-5);
}

TEST(PointsToLaserScanTest, NearestPointOfABeamGivesItsRange) {
  // Beams at 0°, 1°, 2°, 3°; beam 1 holds a far and a near echo.
  std::size_t behind = 99;
  const LaserScan scan = PointsToLaserScan(
      PointsAt({{5.0, 0.0}, {7.0, kDegree}, {2.0, kDegree}, {5.0, 2 * kDegree}, {5.0, 3 * kDegree}}), {}, &behind);
  ASSERT_EQ(scan.ranges_meters.size(), 4u);
  EXPECT_NEAR(scan.ranges_meters[1], 2.0, 1e-5);
  EXPECT_EQ(behind, 1u);
}

TEST(PointsToLaserScanTest, MedianGapIgnoresRunsOfMissingBeams) {
  // 1° beams with three runs of 10 missing beams: the spacing stays 1°.
  std::vector<std::pair<double, double>> range_bearing;
  for (int i = 0; i < 100; ++i) {
    if (i % 30 >= 20) continue;
    range_bearing.emplace_back(3.0, (-50.0 + i) * kDegree);
  }
  const LaserScan scan = PointsToLaserScan(PointsAt(range_bearing));
  EXPECT_NEAR(scan.angle_increment_radians, kDegree, 1e-8);
  ASSERT_EQ(scan.ranges_meters.size(), 100u);
  EXPECT_EQ(scan.ranges_meters[25], static_cast<float>(scan.no_return_range_meters));
  EXPECT_NEAR(scan.ranges_meters[19], 3.0, 1e-5);
}

TEST(PointsToLaserScanTest, EmptyCloudSinglePointAndPointsAtTheOrigin) {
  EXPECT_TRUE(PointsToLaserScan({}).ranges_meters.empty());
  Points2f origin_only;
  origin_only.emplace_back(0.0f, 0.0f);
  EXPECT_TRUE(PointsToLaserScan(origin_only).ranges_meters.empty());
  const LaserScan one = PointsToLaserScan(PointsAt({{3.0, 0.5}, {2.0, 0.5}}));
  ASSERT_EQ(one.ranges_meters.size(), 1u);
  EXPECT_NEAR(one.angle_min_radians, 0.5, 1e-6);
  EXPECT_NEAR(one.ranges_meters[0], 2.0, 1e-5);
}

TEST(PointsToLaserScanTest, MoreBeamsThanMaxBeamsIsALengthError) {
  PcdDirectoryReaderOptions options;
  options.max_beams = 100;
  EXPECT_THROW(PointsToLaserScan(ToPoints(RegularScan()), options), std::length_error);
  options.max_beams = 180;
  EXPECT_EQ(PointsToLaserScan(ToPoints(RegularScan()), options).ranges_meters.size(), 180u);
}

TEST(PointsToLaserScanTest, InvalidOptionsNameTheField) {
  PcdDirectoryReaderOptions options;
  options.no_return_range_meters = 0.0;
  EXPECT_THAT([&] { PointsToLaserScan({}, options); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("no_return_range_meters")));
  options = {};
  options.same_bearing_radians = -1.0;
  EXPECT_THAT([&] { PointsToLaserScan({}, options); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("same_bearing_radians")));
  options = {};
  options.max_beams = 0;
  const std::string dir = testing::MakeTempDir();
  EXPECT_THAT([&] { PcdDirectoryReader reader(dir, options); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("max_beams")));
}

// --- PcdDirectoryReader ---

TEST(PcdDirectoryReaderTest, FileNamesAreTimesTakenInTimeOrder) {
  const std::string dir = testing::MakeTempDir();
  const Points2f points = ToPoints(RegularScan());
  WritePcdScan(dir + "/10.5.pcd", points);
  WritePcdScan(dir + "/9.250000.pcd", points);
  WritePcdScan(dir + "/10.000100.pcd", points);
  WriteFile(dir + "/README.md", "not a scan\n");
  PcdDirectoryReader reader(dir);
  EXPECT_EQ(reader.stats().scans, 3u);
  EXPECT_FALSE(reader.stats().times_from_file);
  const std::vector<Frame> frames = ReadAll(reader);
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(frames[0].timestamp, "9.250000");
  EXPECT_EQ(frames[1].timestamp, "10.000100");
  EXPECT_EQ(frames[2].timestamp, "10.5");
  EXPECT_DOUBLE_EQ(frames[1].time_seconds, 10.0001);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(frames[i].index, i);
    EXPECT_FALSE(frames[i].odom_from_robot.has_value());
    EXPECT_TRUE(testing::PosesNear(Pose2(), frames[i].robot_from_laser, 0.0, 0.0));
    EXPECT_EQ(frames[i].scan.ranges_meters.size(), 180u);
  }
  EXPECT_EQ(reader.stats().frames, 3u);
  EXPECT_EQ(reader.stats().points, 3 * points.size());
}

TEST(PcdDirectoryReaderTest, ScanThroughAFileIsTheOriginalScan) {
  const std::string dir = testing::MakeTempDir();
  const LaserScan original = RegularScan();
  WritePcdScan(dir + "/1.0.pcd", ToPoints(original));
  PcdDirectoryReader reader(dir);
  Frame frame;
  ASSERT_TRUE(reader.Next(frame));
  ASSERT_EQ(frame.scan.ranges_meters.size(), 180u);
  EXPECT_NEAR(frame.scan.angle_min_radians, original.angle_min_radians, 1e-6);
  EXPECT_NEAR(frame.scan.angle_increment_radians, original.angle_increment_radians, 1e-8);
  for (std::size_t i = 0; i < 180; ++i) {
    const bool no_return = original.ranges_meters[i] >= original.no_return_range_meters;
    EXPECT_NEAR(frame.scan.ranges_meters[i], no_return ? frame.scan.no_return_range_meters : original.ranges_meters[i],
                1e-5)
        << "beam " << i;
  }
  EXPECT_FALSE(reader.Next(frame));
}

TEST(PcdDirectoryReaderTest, TimesFileGivesTheTimesAndTheOrder) {
  const std::string dir = testing::MakeTempDir();
  const Points2f points = ToPoints(RegularScan());
  WritePcdScan(dir + "/b.pcd", points);
  WritePcdScan(dir + "/a.pcd", points);
  WritePcdScan(dir + "/unlisted.pcd", points);
  WriteFile(dir + "/times.txt", "# file seconds\n\nb.pcd 100.25\na.pcd\t100.5  # c\n");
  // The trailing "# c" is a third field: an error. Without it the file is valid.
  ExpectInputError([&] { PcdDirectoryReader reader(dir); }, dir + "/times.txt", 4, "expected 2 fields");
  WriteFile(dir + "/times.txt", "# file seconds\n\nb.pcd 100.25\na.pcd\t100.5\n");
  PcdDirectoryReader reader(dir);
  EXPECT_TRUE(reader.stats().times_from_file);
  const std::vector<Frame> frames = ReadAll(reader);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].timestamp, "100.25");
  EXPECT_EQ(frames[1].timestamp, "100.5");
  EXPECT_DOUBLE_EQ(frames[1].time_seconds, 100.5);
}

TEST(PcdDirectoryReaderTest, OdometryIsInterpolatedAtTheScanTimes) {
  const std::string dir = testing::MakeTempDir();
  const Points2f points = ToPoints(RegularScan());
  for (const char* name : {"0.5.pcd", "1.0.pcd", "1.5.pcd", "2.75.pcd", "3.5.pcd"})
    WritePcdScan(dir + "/" + name, points);
  // Headings 170° at t = 1 and -170° at t = 2: the shortest turn is +20° through 180°.
  const double q1 = std::sin(170.0 * kDegree / 2.0), w1 = std::cos(170.0 * kDegree / 2.0);
  const double q2 = std::sin(-170.0 * kDegree / 2.0), w2 = std::cos(-170.0 * kDegree / 2.0);
  WriteFile(dir + "/odometry.tum",
            "# t x y z qx qy qz qw\n"
            "1.0 0 0 0 0 0 " +
                std::to_string(q1) + " " + std::to_string(w1) + "\n" + "2.0 1 2 0 0 0 " + std::to_string(q2) + " " +
                std::to_string(w2) + "\n" + "3.0 3 2 0 0 0 0 1\n");
  PcdDirectoryReader reader(dir);
  EXPECT_EQ(reader.stats().odometry_samples, 3u);
  const std::vector<Frame> frames = ReadAll(reader);
  ASSERT_EQ(frames.size(), 5u);
  EXPECT_FALSE(frames[0].odom_from_robot.has_value());  // before the first sample
  ASSERT_TRUE(frames[1].odom_from_robot.has_value());
  EXPECT_TRUE(testing::PosesNear(Pose2(0, 0, 170 * kDegree), *frames[1].odom_from_robot, 1e-9, 1e-5));
  ASSERT_TRUE(frames[2].odom_from_robot.has_value());
  EXPECT_TRUE(testing::PosesNear(Pose2(0.5, 1.0, 180 * kDegree), *frames[2].odom_from_robot, 1e-9, 1e-5));
  ASSERT_TRUE(frames[3].odom_from_robot.has_value());
  const double heading = std::atan2(2.0 * q2 * w2, w2 * w2 - q2 * q2);  // -170°, then 3/4 of the way to 0
  EXPECT_TRUE(testing::PosesNear(Pose2(2.5, 2.0, 0.25 * heading), *frames[3].odom_from_robot, 1e-9, 1e-5));
  EXPECT_FALSE(frames[4].odom_from_robot.has_value());  // after the last sample
  EXPECT_EQ(reader.stats().frames_outside_odometry, 2u);
}

TEST(PcdDirectoryReaderTest, WithoutUseOdometryTheFileIsNotRead) {
  const std::string dir = testing::MakeTempDir();
  WritePcdScan(dir + "/1.0.pcd", ToPoints(RegularScan()));
  WriteFile(dir + "/odometry.tum", "this is no TUM line\n");
  ExpectInputError([&] { PcdDirectoryReader reader(dir); }, dir + "/odometry.tum", 1, "expected 8 fields");
  PcdDirectoryReaderOptions options;
  options.use_odometry = false;
  PcdDirectoryReader reader(dir, options);
  const std::vector<Frame> frames = ReadAll(reader);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_FALSE(frames[0].odom_from_robot.has_value());
  EXPECT_EQ(reader.stats().odometry_samples, 0u);
}

TEST(PcdDirectoryReaderTest, OdometryWhoseTimeGoesBackIsAnErrorNamingTheLine) {
  const std::string dir = testing::MakeTempDir();
  WritePcdScan(dir + "/1.0.pcd", ToPoints(RegularScan()));
  WriteFile(dir + "/odometry.tum", "1.0 0 0 0 0 0 0 1\n# comment\n2.0 0 0 0 0 0 0 1\n1.5 0 0 0 0 0 0 1\n");
  ExpectInputError([&] { PcdDirectoryReader reader(dir); }, dir + "/odometry.tum", 4,
                   "time 1.5 is before the previous pose's 2.0");
}

TEST(PcdDirectoryReaderTest, EmptyCloudIsTheLastLayoutWithNoReturns) {
  const std::string dir = testing::MakeTempDir();
  const LaserScan original = RegularScan();
  WritePcdScan(dir + "/1.0.pcd", ToPoints(original));
  WritePcdScan(dir + "/2.0.pcd", {});
  PcdDirectoryReader reader(dir);
  const std::vector<Frame> frames = ReadAll(reader);
  ASSERT_EQ(frames.size(), 2u);
  ASSERT_EQ(frames[1].scan.ranges_meters.size(), 180u);
  EXPECT_EQ(frames[1].scan.angle_min_radians, frames[0].scan.angle_min_radians);
  EXPECT_EQ(frames[1].scan.angle_increment_radians, frames[0].scan.angle_increment_radians);
  for (const float range : frames[1].scan.ranges_meters)
    EXPECT_EQ(range, static_cast<float>(frames[1].scan.no_return_range_meters));
}

TEST(PcdDirectoryReaderTest, MissingDirectoryIsAnError) {
  const std::string dir = testing::MakeTempDir() + "/nothing_here";
  ExpectInputError([&] { PcdDirectoryReader reader(dir); }, dir, 0, "no such directory");
  const std::string file = testing::WriteText("plain.txt", "x\n");
  ExpectInputError([&] { PcdDirectoryReader reader(file); }, file, 0, "not a directory");
}

TEST(PcdDirectoryReaderTest, DirectoryWithoutScansIsAnError) {
  const std::string dir = testing::MakeTempDir();
  WriteFile(dir + "/notes.txt", "x\n");
  ExpectInputError([&] { PcdDirectoryReader reader(dir); }, dir, 0, "no *.pcd files");
  WriteFile(dir + "/times.txt", "# nothing\n");
  ExpectInputError([&] { PcdDirectoryReader reader(dir); }, dir + "/times.txt", 0, "lists no scans");
}

TEST(PcdDirectoryReaderTest, FileNameThatIsNotATimeIsAnErrorWithoutTimesFile) {
  const std::string dir = testing::MakeTempDir();
  WritePcdScan(dir + "/1.0.pcd", ToPoints(RegularScan()));
  WritePcdScan(dir + "/scan_0002.pcd", ToPoints(RegularScan()));
  ExpectInputError([&] { PcdDirectoryReader reader(dir); }, dir + "/scan_0002.pcd", 0, "not a time in seconds");
  WritePcdScan(dir + "/nan.pcd", ToPoints(RegularScan()));
  std::remove((dir + "/scan_0002.pcd").c_str());
  ExpectInputError([&] { PcdDirectoryReader reader(dir); }, dir + "/nan.pcd", 0, "not a time");
  // With a times.txt, names are free.
  WriteFile(dir + "/times.txt", "nan.pcd 3.0\n1.0.pcd 4.0\n");
  PcdDirectoryReader reader(dir);
  EXPECT_EQ(ReadAll(reader).size(), 2u);
}

TEST(PcdDirectoryReaderTest, BadTimesFileLinesAreErrorsNamingTheLine) {
  const std::string dir = testing::MakeTempDir();
  WritePcdScan(dir + "/a.pcd", ToPoints(RegularScan()));
  const std::string times = dir + "/times.txt";
  const auto expect = [&](const std::string& text, std::size_t line, const std::string& message) {
    WriteFile(times, text);
    ExpectInputError([&] { PcdDirectoryReader reader(dir); }, times, line, message);
  };
  expect("# header\na.pcd 1.0\na.pcd\n", 3, "expected 2 fields");
  expect("a.pcd one\n", 1, "time is not a finite number: 'one'");
  expect("a.pcd inf\n", 1, "not a finite number");
  expect("a.pcd 1.0\n\nmissing.pcd 2.0\n", 3, "no file 'missing.pcd'");
  expect("a.pcd 1.0\na.pcd 2.0\n", 2, "listed twice (first on line 1)");
}

TEST(PcdDirectoryReaderTest, UnreadablePcdIsAnErrorWhenRead) {
  const std::string dir = testing::MakeTempDir();
  WritePcdScan(dir + "/1.0.pcd", ToPoints(RegularScan()));
  WriteFile(dir + "/2.0.pcd", "this is not a point cloud\n");
  PcdDirectoryReader reader(dir);
  Frame frame;
  ASSERT_TRUE(reader.Next(frame));
  ExpectInputError([&] { reader.Next(frame); }, dir + "/2.0.pcd", 0, "not a PCD file");
}

TEST(PcdDirectoryReaderTest, CloudNeedingTooManyBeamsIsAnErrorNamingTheFile) {
  const std::string dir = testing::MakeTempDir();
  WritePcdScan(dir + "/1.0.pcd", ToPoints(RegularScan()));
  PcdDirectoryReaderOptions options;
  options.max_beams = 50;
  PcdDirectoryReader reader(dir, options);
  Frame frame;
  ExpectInputError([&] { reader.Next(frame); }, dir + "/1.0.pcd", 0, "max_beams");
}

}  // namespace
}  // namespace raslam::io
