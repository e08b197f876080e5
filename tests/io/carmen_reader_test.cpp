#include "raslam/io/carmen_reader.hpp"

#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "raslam/core/errors.hpp"
#include "raslam/io/trajectory_io.hpp"
#include "test_support.hpp"

namespace raslam::io {
namespace {

using ::raslam::testing::ReadText;
using ::raslam::testing::WriteText;

using ::testing::HasSubstr;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegree = kPi / 180.0;

std::string WriteGzip(const std::string& name, const std::string& text) {
  const std::string path = testing::MakeTempDir() + "/" + name;
  gzFile file = gzopen(path.c_str(), "wb");
  if (file == nullptr) throw std::runtime_error("gzopen failed");
  if (!text.empty() && gzwrite(file, text.data(), static_cast<unsigned>(text.size())) <= 0) {
    throw std::runtime_error("gzwrite failed");
  }
  gzclose(file);
  return path;
}

// "FLASER n r ... r <poses> <timestamp> nohost <logger>", all n ranges equal to `range`.
std::string Flaser(const std::string& name, int n, const std::string& range, const std::string& poses,
                   const std::string& timestamp) {
  std::ostringstream line;
  line << name << ' ' << n;
  for (int i = 0; i < n; ++i) line << ' ' << range;
  line << ' ' << poses << ' ' << timestamp << " nohost 0.5\n";
  return line.str();
}

std::string Flaser(int n, const std::string& timestamp) {
  return Flaser("FLASER", n, "1.50", "0 0 0 0 0 0", timestamp);
}

struct ReadResult {
  std::vector<Frame> frames;
  CarmenStats stats;
};

ReadResult ReadAll(const std::string& path, const CarmenReaderOptions& options = {}) {
  CarmenReader reader(path, options);
  ReadResult result;
  Frame frame;
  while (reader.Next(frame)) result.frames.push_back(frame);
  result.stats = reader.stats();
  return result;
}

// Reads the whole file expecting an InputError at `line` whose message contains `text`.
::testing::AssertionResult FailsAt(const std::string& path, std::size_t line, const std::string& text,
                                   const CarmenReaderOptions& options = {}) {
  try {
    ReadAll(path, options);
  } catch (const InputError& error) {
    if (error.file() != path) {
      return ::testing::AssertionFailure() << "error names file " << error.file();
    }
    if (error.line() != line || error.message().find(text) == std::string::npos) {
      return ::testing::AssertionFailure()
             << "expected line " << line << " with '" << text << "', got: " << error.what();
    }
    return ::testing::AssertionSuccess() << error.what();
  }
  return ::testing::AssertionFailure() << "no InputError";
}

// Builds a ROBOTLASERk/RAWLASERk line: the header fields, the ranges, `remissions`, then `tail`.
std::string LaserLine(const std::string& name, const std::string& start_angle, const std::string& resolution,
                      const std::string& max_range, const std::vector<std::string>& ranges,
                      const std::vector<std::string>& remissions, const std::string& tail) {
  std::ostringstream line;
  line << name << " 0 " << start_angle << " 3.141593 " << resolution << ' ' << max_range << " 0.01 0 " << ranges.size();
  for (const auto& r : ranges) line << ' ' << r;
  line << ' ' << remissions.size();
  for (const auto& r : remissions) line << ' ' << r;
  line << ' ' << tail << '\n';
  return line.str();
}

TEST(CarmenReaderTest, FlaserFillsTheRecordedFields) {
  std::string text = "FLASER 180";
  for (int i = 0; i < 180; ++i) text += " " + std::to_string(1 + i % 7) + ".25";
  text += " 1.0 2.0 0.5 1.0 2.0 0.5 12.500000 nohost 0.25\n";
  const auto result = ReadAll(WriteText("log.clf", text));
  ASSERT_EQ(result.frames.size(), 1u);
  const Frame& frame = result.frames[0];
  EXPECT_EQ(frame.index, 0u);
  EXPECT_EQ(frame.timestamp, "12.500000");
  EXPECT_DOUBLE_EQ(frame.time_seconds, 12.5);
  ASSERT_EQ(frame.scan.ranges_meters.size(), 180u);
  EXPECT_FLOAT_EQ(frame.scan.ranges_meters[0], 1.25f);
  EXPECT_FLOAT_EQ(frame.scan.ranges_meters[8], 2.25f);
  EXPECT_DOUBLE_EQ(frame.scan.angle_min_radians, -90 * kDegree);
  EXPECT_DOUBLE_EQ(frame.scan.angle_increment_radians, 1 * kDegree);  // last beam at +89°
  EXPECT_DOUBLE_EQ(frame.scan.no_return_range_meters, 50.0);
  EXPECT_TRUE(testing::PosesNear(Pose2(), frame.robot_from_laser, 0, 0));
  ASSERT_TRUE(frame.odom_from_robot.has_value());
  EXPECT_TRUE(testing::PosesNear(Pose2(1.0, 2.0, 0.5), *frame.odom_from_robot, 1e-12, 1e-12));
}

TEST(CarmenReaderTest, FlaserAnglesSpanHalfACircle) {
  const auto odd = ReadAll(WriteText("odd.clf", Flaser(361, "1.0")));
  EXPECT_DOUBLE_EQ(odd.frames[0].scan.angle_increment_radians, 0.5 * kDegree);
  const auto three = ReadAll(WriteText("three.clf", Flaser(3, "1.0")));
  EXPECT_DOUBLE_EQ(three.frames[0].scan.angle_increment_radians, 90 * kDegree);
  const auto even = ReadAll(WriteText("even.clf", Flaser(4, "1.0")));
  EXPECT_DOUBLE_EQ(even.frames[0].scan.angle_min_radians, -90 * kDegree);
  EXPECT_DOUBLE_EQ(even.frames[0].scan.angle_increment_radians, 45 * kDegree);
}

TEST(CarmenReaderTest, NoReturnRangeOptionAppliesToFlaser) {
  CarmenReaderOptions options;
  options.no_return_range_meters = 80.0;
  const auto result = ReadAll(WriteText("log.clf", Flaser(5, "1.0")), options);
  EXPECT_DOUBLE_EQ(result.frames[0].scan.no_return_range_meters, 80.0);
}

TEST(CarmenReaderTest, FrontLaserOffsetParamMountsTheLaser) {
  const std::string text =
      "PARAM robot_frontlaser_offset 0.25 nohost 0\n"
      "PARAM robot_use_laser on nohost 0\n" +
      Flaser(5, "1.0");
  const auto result = ReadAll(WriteText("log.clf", text));
  EXPECT_EQ(result.stats.params, 2u);
  EXPECT_TRUE(testing::PosesNear(Pose2(0.25, 0, 0), result.frames[0].robot_from_laser, 1e-12, 0));
}

TEST(CarmenReaderTest, RlaserIsLaserTwoMountedBackwards) {
  const std::string text = "PARAM robot_rearlaser_offset 0.1\n" + Flaser(5, "1.0") +
                           Flaser("RLASER", 4, "2.0", "0 0 0 3 4 1", "1.1") + Flaser(5, "1.2");
  CarmenReaderOptions options;
  options.laser_id = 2;
  const auto result = ReadAll(WriteText("log.clf", text), options);
  ASSERT_EQ(result.frames.size(), 1u);
  EXPECT_EQ(result.stats.other_laser_scans, 2u);
  const Frame& frame = result.frames[0];
  EXPECT_EQ(frame.index, 0u);
  EXPECT_EQ(frame.timestamp, "1.1");
  EXPECT_EQ(frame.scan.ranges_meters.size(), 4u);
  EXPECT_DOUBLE_EQ(frame.scan.angle_increment_radians, 45 * kDegree);
  // CARMEN's robot_laser.c puts the rear laser at odom + offset along the laser's heading.
  EXPECT_TRUE(testing::PosesNear(Pose2(-0.1, 0, kPi), frame.robot_from_laser, 1e-12, 1e-12));
  EXPECT_TRUE(testing::PosesNear(Pose2(3, 4, 1), *frame.odom_from_robot, 1e-12, 1e-12));
}

TEST(CarmenReaderTest, RobotLaserStatesItsAnglesRangeAndMounting) {
  const Pose2 robot(1.0, -2.0, 0.7);
  const Pose2 robot_from_laser(0.2, 0.05, 0.1);
  const Pose2 laser = robot * robot_from_laser;
  std::ostringstream tail;
  tail.precision(17);
  tail << laser.x() << ' ' << laser.y() << ' ' << laser.theta() << ' ' << robot.x() << ' ' << robot.y() << ' '
       << robot.theta() << " 0.3 0.1 0.5 0.4 1000000.0 100.25 host 0.1";
  const std::string text =
      LaserLine("ROBOTLASER1", "-1.5", "0.25", "30.0", {"1.0", "2.0", "30.0"}, {"0.1", "0.2", "0.3"}, tail.str());
  const auto result = ReadAll(WriteText("log.clf", text));
  ASSERT_EQ(result.frames.size(), 1u);
  const Frame& frame = result.frames[0];
  EXPECT_EQ(frame.timestamp, "100.25");
  EXPECT_DOUBLE_EQ(frame.scan.angle_min_radians, -1.5);
  EXPECT_DOUBLE_EQ(frame.scan.angle_increment_radians, 0.25);
  EXPECT_DOUBLE_EQ(frame.scan.no_return_range_meters, 30.0);
  EXPECT_EQ(frame.scan.ranges_meters, (std::vector<float>{1.0f, 2.0f, 30.0f}));
  EXPECT_TRUE(testing::PosesNear(robot_from_laser, frame.robot_from_laser, 1e-12, 1e-12));
  EXPECT_TRUE(testing::PosesNear(robot, *frame.odom_from_robot, 1e-12, 1e-12));
}

TEST(CarmenReaderTest, RobotLaserTwoIsTheRearLaser) {
  const std::string tail = "0 0 0 0 0 0 0 0 0 0 0 5.0 host 0.1";
  const std::string text = LaserLine("ROBOTLASER1", "-1.5", "0.5", "8", {"1", "2"}, {}, tail) +
                           LaserLine("ROBOTLASER2", "-1.5", "0.5", "8", {"3"}, {}, tail);
  CarmenReaderOptions options;
  options.laser_id = 2;
  const auto result = ReadAll(WriteText("log.clf", text), options);
  ASSERT_EQ(result.frames.size(), 1u);
  EXPECT_EQ(result.frames[0].scan.ranges_meters, std::vector<float>{3.0f});
  EXPECT_EQ(result.stats.other_laser_scans, 1u);
}

TEST(CarmenReaderTest, RawLaserTakesOdometryFromTheLatestOdom) {
  const std::string text = LaserLine("RAWLASER1", "-1.57", "0.0174", "0.0", {"1", "2"}, {}, "10.0 host 0") +
                           "ODOM 1.0 2.0 0.3 0.1 0.0 0.0 10.05 host 0\n" +
                           LaserLine("RAWLASER1", "-1.57", "0.0174", "20.0", {"1", "2"}, {}, "10.1 host 0") +
                           "ODOM 1.5 2.5 0.4 0.1 0.0 0.0 10.15 host 0\n" +
                           LaserLine("RAWLASER1", "-1.57", "0.0174", "20.0", {"1", "2"}, {"7", "8"}, "10.2 host 0");
  CarmenReaderOptions options;
  options.no_return_range_meters = 60.0;
  const auto result = ReadAll(WriteText("log.clf", text), options);
  ASSERT_EQ(result.frames.size(), 3u);
  EXPECT_EQ(result.stats.odometry_messages, 2u);
  EXPECT_FALSE(result.frames[0].odom_from_robot.has_value());            // no ODOM seen yet
  EXPECT_DOUBLE_EQ(result.frames[0].scan.no_return_range_meters, 60.0);  // maximum_range 0
  EXPECT_DOUBLE_EQ(result.frames[0].scan.angle_min_radians, -1.57);
  EXPECT_DOUBLE_EQ(result.frames[0].scan.angle_increment_radians, 0.0174);
  EXPECT_TRUE(testing::PosesNear(Pose2(1.0, 2.0, 0.3), *result.frames[1].odom_from_robot, 1e-12, 1e-12));
  EXPECT_DOUBLE_EQ(result.frames[1].scan.no_return_range_meters, 20.0);
  EXPECT_TRUE(testing::PosesNear(Pose2(1.5, 2.5, 0.4), *result.frames[2].odom_from_robot, 1e-12, 1e-12));
  EXPECT_EQ(result.frames[2].index, 2u);
}

TEST(CarmenReaderTest, RawLaserThreeAndFourAreSelectable) {
  const std::string text = LaserLine("RAWLASER3", "-1", "0.5", "10", {"1"}, {}, "1.0 host 0") +
                           LaserLine("RAWLASER4", "-1", "0.5", "10", {"2", "3"}, {}, "1.1 host 0") +
                           LaserLine("RAWLASER1", "-1", "0.5", "10", {"4"}, {}, "1.2 host 0");
  CarmenReaderOptions options;
  options.laser_id = 4;
  const auto result = ReadAll(WriteText("log.clf", text), options);
  ASSERT_EQ(result.frames.size(), 1u);
  EXPECT_EQ(result.frames[0].scan.ranges_meters, (std::vector<float>{2.0f, 3.0f}));
  EXPECT_EQ(result.stats.other_laser_scans, 2u);
}

TEST(CarmenReaderTest, WithoutOdometryOdomLinesAndFieldsAreIgnored) {
  const std::string text = "ODOM not even a valid line\n" + Flaser("FLASER", 3, "1.0", "0 0 0 bad odom fields", "1.0") +
                           "ODOM 1 2 3 0 0 0 1.05 host 0\n" +
                           LaserLine("RAWLASER1", "-1", "1", "10", {"1"}, {}, "1.1 host 0");
  CarmenReaderOptions options;
  options.use_odometry = false;
  const auto result = ReadAll(WriteText("log.clf", text), options);
  EXPECT_EQ(result.stats.odometry_messages, 2u);
  ASSERT_EQ(result.frames.size(), 2u);
  EXPECT_FALSE(result.frames[0].odom_from_robot.has_value());
  EXPECT_FALSE(result.frames[1].odom_from_robot.has_value());
  // With odometry on, the same file is malformed.
  EXPECT_TRUE(FailsAt(WriteText("log.clf", text), 1, "ODOM: expected 10 fields, found 6"));
}

TEST(CarmenReaderTest, CommentsBlankLinesAndUnknownTypesAreCounted) {
  const std::string text =
      "# a comment\n"
      "\n"
      "   \t \n"
      "#FLASER 3 not parsed\n"
      "SYNC tag1\n"
      "TRUEPOS 1 2 3 1 2 3 1.0 host 0\n" +
      Flaser(3, "1.0") +
      "NMEA-GGA whatever\n"
      "SYNC tag2\n"
      "message hello\n";
  const auto result = ReadAll(WriteText("log.clf", text));
  EXPECT_EQ(result.frames.size(), 1u);
  EXPECT_EQ(result.stats.lines, 10u);
  EXPECT_EQ(result.stats.comments, 4u);
  EXPECT_EQ(result.stats.skipped_unknown, 5u);
  EXPECT_EQ(result.stats.unknown_types,
            (std::map<std::string, std::size_t>{{"NMEA-GGA", 1}, {"SYNC", 2}, {"TRUEPOS", 1}, {"message", 1}}));
}

TEST(CarmenReaderTest, GzipAndPlainTextReadTheSame) {
  std::string text = "PARAM robot_frontlaser_offset 0.1 nohost 0\n";
  for (int i = 0; i < 50; ++i) {
    text += "ODOM " + std::to_string(i) + " 0 0 0 0 0 " + std::to_string(i) + ".05 host 0\n";
    text += Flaser("FLASER", 181, std::to_string(i % 9) + ".5", "0 0 0 " + std::to_string(i) + " 1 0.5",
                   std::to_string(i) + ".1");
  }
  const auto plain = ReadAll(WriteText("log.clf", text));
  const auto gzip = ReadAll(WriteGzip("log.clf.gz", text));
  ASSERT_EQ(plain.frames.size(), 50u);
  ASSERT_EQ(gzip.frames.size(), 50u);
  EXPECT_EQ(gzip.stats.lines, 101u);
  for (std::size_t i = 0; i < 50; ++i) {
    EXPECT_EQ(gzip.frames[i].index, i);
    EXPECT_EQ(gzip.frames[i].timestamp, plain.frames[i].timestamp);
    EXPECT_EQ(gzip.frames[i].scan.ranges_meters, plain.frames[i].scan.ranges_meters);
    EXPECT_TRUE(testing::PosesNear(*plain.frames[i].odom_from_robot, *gzip.frames[i].odom_from_robot, 0, 0));
  }
  EXPECT_EQ(gzip.frames[7].timestamp, "7.1");
  EXPECT_FLOAT_EQ(gzip.frames[7].scan.ranges_meters[0], 7.5f);
  EXPECT_TRUE(testing::PosesNear(Pose2(0.1, 0, 0), gzip.frames[7].robot_from_laser, 1e-12, 0));
}

TEST(CarmenReaderTest, ReadsLinesLongerThanOneBufferAndCrLf) {
  std::string text = Flaser("FLASER", 3001, "12.345678", "0 0 0 0 0 0", "1.0");  // ~30 kB
  text.insert(text.size() - 1, "\r");
  text += Flaser(3, "2.0");
  const auto result = ReadAll(WriteGzip("log.clf.gz", text));
  ASSERT_EQ(result.frames.size(), 2u);
  ASSERT_EQ(result.frames[0].scan.ranges_meters.size(), 3001u);
  EXPECT_FLOAT_EQ(result.frames[0].scan.ranges_meters[3000], 12.345678f);
  EXPECT_EQ(result.frames[1].timestamp, "2.0");
}

TEST(CarmenReaderTest, NextResetsTheEstimatedFieldsOfTheFrame) {
  CarmenReader reader(WriteText("log.clf", Flaser(3, "1.0") + Flaser(3, "2.0")));
  Frame frame;
  frame.points_robot.emplace_back(1.0f, 2.0f);
  frame.motion_source = MotionSource::kScanMatch;
  frame.match.accepted = true;
  frame.map_from_robot.mean = Pose2(5, 5, 1);
  ASSERT_TRUE(reader.Next(frame));
  EXPECT_TRUE(frame.points_robot.empty());
  EXPECT_EQ(frame.motion_source, MotionSource::kNone);
  EXPECT_FALSE(frame.match.accepted);
  EXPECT_TRUE(testing::PosesNear(Pose2(), frame.map_from_robot.mean, 0, 0));
  ASSERT_TRUE(reader.Next(frame));
  EXPECT_EQ(frame.index, 1u);
  EXPECT_FALSE(reader.Next(frame));
  EXPECT_FALSE(reader.Next(frame));
  EXPECT_EQ(reader.stats().frames, 2u);
}

TEST(CarmenReaderTest, SmallTimeRegressionsAreKeptAndCounted) {
  const std::string text = Flaser(3, "13.0") + Flaser(3, "12.5") + Flaser(3, "12.8") +
                           Flaser("RLASER", 3, "1", "0 0 0 0 0 0", "1.0") + Flaser(3, "14.0");
  const auto result = ReadAll(WriteText("log.clf", text));
  ASSERT_EQ(result.frames.size(), 4u);
  EXPECT_EQ(result.frames[1].timestamp, "12.5");
  EXPECT_EQ(result.stats.time_regressions, 1u);  // 12.5 after 13.0; RLASER has its own clock
  CarmenReaderOptions strict;
  strict.max_time_regression_seconds = 0.0;
  EXPECT_TRUE(FailsAt(WriteText("log.clf", text), 2, "FLASER: time goes backwards: 12.5 after 13.0", strict));
}

// ---- Malformed input: every error names the line.

TEST(CarmenReaderTest, TimeGoingBackwardsIsAnError) {
  const std::string text = Flaser(3, "13.0") + "ODOM 0 0 0 0 0 0 1.0 host 0\n" + Flaser(3, "14.0") + Flaser(3, "8.5");
  EXPECT_TRUE(FailsAt(WriteText("log.clf", text), 4, "time goes backwards: 8.5 after 14.0"));
}

TEST(CarmenReaderTest, FlaserFieldCountErrors) {
  std::string short_line = Flaser(180, "1.0");
  short_line.erase(short_line.find(" nohost"), 7);  // drop the host: 190 fields
  EXPECT_TRUE(
      FailsAt(WriteText("a.clf", "# c\n" + short_line), 2, "FLASER: expected 191 fields for 180 beams, found 190"));
  EXPECT_TRUE(FailsAt(WriteText("b.clf", Flaser(3, "1.0") + "FLASER 3 1 1 1 1 0 0 0 0 0 0 2.0 h 0\n"), 2,
                      "FLASER: expected 14 fields for 3 beams, found 15"));
  EXPECT_TRUE(FailsAt(WriteText("c.clf", "FLASER\n"), 1, "FLASER: missing beam count"));
  // The declared count disagrees with the ranges given.
  EXPECT_TRUE(FailsAt(WriteText("d.clf", "FLASER 5 1 1 1 1 0 0 0 0 0 0 2.0 h 0\n"), 1,
                      "expected 16 fields for 5 beams, found 15"));
}

TEST(CarmenReaderTest, BadBeamCounts) {
  EXPECT_TRUE(FailsAt(WriteText("a.clf", "FLASER -2 0 0 0 0 0 0 1.0 h 0\n"), 1, "FLASER: negative beam count -2"));
  EXPECT_TRUE(FailsAt(WriteText("b.clf", "FLASER 200000 1\n"), 1, "FLASER: beam count 200000 is absurd"));
  EXPECT_TRUE(FailsAt(WriteText("c.clf", "FLASER 3.0 1 1 1 0 0 0 0 0 0 1.0 h 0\n"), 1,
                      "FLASER: beam count is not an integer: '3.0'"));
}

TEST(CarmenReaderTest, BadNumbers) {
  EXPECT_TRUE(FailsAt(WriteText("a.clf", Flaser(3, "1.0") + Flaser("FLASER", 3, "1.5x", "0 0 0 0 0 0", "2.0")), 2,
                      "FLASER: range 0 is not a number: '1.5x'"));
  EXPECT_TRUE(FailsAt(WriteText("b.clf", Flaser("FLASER", 3, "nan", "0 0 0 0 0 0", "2.0")), 1,
                      "FLASER: range 0 is not finite: 'nan'"));
  EXPECT_TRUE(FailsAt(WriteText("d.clf", Flaser("FLASER", 3, "1", "0 0 0 0 0 0", "2.0s")), 1,
                      "FLASER: ipc_timestamp is not a number: '2.0s'"));
  EXPECT_TRUE(FailsAt(WriteText("e.clf", Flaser("FLASER", 3, "1", "0 0 0 0 1e999 0", "2.0")), 1,
                      "FLASER: odom_y is out of range: '1e999'"));
  EXPECT_TRUE(FailsAt(WriteText("f.clf", "FLASER 2 1 1 0 0 0 0 0 0 2.0 host zero\n"), 1,
                      "FLASER: logger_timestamp is not a number: 'zero'"));
  EXPECT_TRUE(FailsAt(WriteText("g.clf",
                                "FLASER 2 1 1 0 0 0 0 0 0 2.0 host 0\n"
                                "ODOM 1 2 x 0 0 0 3.0 host 0\n"),
                      2, "ODOM: theta is not a number: 'x'"));
}

// A failed odometry reading ("nan", "inf") is a fault of the robot, not of the file: the frame
// carries a pose of NaNs, which the pipeline ignores and counts (Faults.AllNanOdometry).
TEST(CarmenReaderTest, NonFiniteOdometryIsPassedOnAsNan) {
  const ReadResult result = ReadAll(
      WriteText("odom.clf", Flaser("FLASER", 3, "1", "0 0 0 inf 0 0", "2.0") + "ODOM nan 0 0 0 0 0 3.0 host 0\n" +
                                LaserLine("RAWLASER1", "-1.57", "0.0174", "20.0", {"1", "2"}, {}, "3.5 host 0")));
  ASSERT_EQ(result.frames.size(), 2u);
  ASSERT_TRUE(result.frames[0].odom_from_robot);
  EXPECT_TRUE(std::isnan(result.frames[0].odom_from_robot->x()));
  ASSERT_TRUE(result.frames[1].odom_from_robot);  // from the ODOM line before it
  EXPECT_TRUE(std::isnan(result.frames[1].odom_from_robot->x()));
  // Still an error: a malformed number, and one out of range.
  EXPECT_TRUE(FailsAt(WriteText("bad.clf", Flaser("FLASER", 3, "1", "0 0 0 nan1 0 0", "2.0")), 1,
                      "FLASER: odom_x is not a number: 'nan1'"));
}

TEST(CarmenReaderTest, NegativeRangeIsAnError) {
  const std::string text = "FLASER 3 1.0 2.0 -0.5 0 0 0 0 0 0 1.0 host 0\n";
  EXPECT_TRUE(FailsAt(WriteText("log.clf", text), 1, "FLASER: negative range -0.5 at beam 2"));
}

TEST(CarmenReaderTest, RobotLaserAndRawLaserFieldCountErrors) {
  const std::string tail = "0 0 0 0 0 0 0 0 0 0 0 5.0 host 0.1";
  EXPECT_TRUE(FailsAt(WriteText("a.clf", "ROBOTLASER1 0 -1.5 3.1 0.5\n"), 1,
                      "ROBOTLASER1: expected at least 24 fields, found 5"));
  EXPECT_TRUE(FailsAt(WriteText("b.clf", "ROBOTLASER1 0 -1.5 3.1 0.5 8 0.01 0 -3 0\n"), 1,
                      "ROBOTLASER1: negative num_readings -3"));
  EXPECT_TRUE(FailsAt(WriteText("c.clf", "ROBOTLASER1 0 -1.5 3.1 0.5 8 0.01 0 300000 0\n"), 1,
                      "ROBOTLASER1: num_readings 300000 is absurd"));
  // Ranges cut short: not even room for num_remissions and the trailer.
  EXPECT_TRUE(FailsAt(WriteText("d.clf", "ROBOTLASER1 0 -1.5 3.1 0.5 8 0.01 0 5 1 2 3 " + tail + "\n"), 1,
                      "ROBOTLASER1: expected at least 29 fields for 5 readings, found 26"));
  // Claims 2 remissions, gives 1.
  EXPECT_TRUE(FailsAt(WriteText("e.clf", "ROBOTLASER1 0 -1.5 3.1 0.5 8 0.01 0 2 1 2 2 1 " + tail + "\n"), 1,
                      "ROBOTLASER1: expected 28 fields for 2 readings and 2 remissions, found 27"));
  EXPECT_TRUE(FailsAt(WriteText("f.clf", LaserLine("RAWLASER2", "-1.5", "0.5", "8", {"1"}, {}, "5.0 host 0 extra")), 1,
                      "RAWLASER2: expected 14 fields for 1 readings and 0 remissions, found 15"));
  EXPECT_TRUE(FailsAt(WriteText("g.clf", LaserLine("RAWLASER1", "-1.5", "0.5", "8", {"1", "-2"}, {}, "5.0 host 0")), 1,
                      "RAWLASER1: negative range -2 at beam 1"));
  EXPECT_TRUE(FailsAt(WriteText("h.clf", LaserLine("ROBOTLASER1", "-1.5", "0.5", "8", {"1"}, {},
                                                   "0 0 0 0 0 0 0 0 0 0 turn 5.0 host 0.1")),
                      1, "ROBOTLASER1: turn_axis is not a number: 'turn'"));
}

TEST(CarmenReaderTest, OdomAndParamErrors) {
  EXPECT_TRUE(
      FailsAt(WriteText("a.clf", "ODOM 1 2 3 0 0 0 1.0 host 0 extra\n"), 1, "ODOM: expected 10 fields, found 11"));
  EXPECT_TRUE(FailsAt(WriteText("b.clf", "PARAM robot_frontlaser_offset\n"), 1,
                      "PARAM: expected a name and a value, found 2 fields"));
  EXPECT_TRUE(FailsAt(WriteText("c.clf", "# x\nPARAM robot_rearlaser_offset far nohost 0\n"), 2,
                      "PARAM: robot_rearlaser_offset is not a number: 'far'"));
}

TEST(CarmenReaderTest, BinaryGarbageIsAnError) {
  std::string text = Flaser(3, "1.0") + Flaser(3, "2.0");
  text[text.size() - 5] = '\0';  // a NUL in line 2
  EXPECT_TRUE(FailsAt(WriteText("a.clf", text), 2, "binary data: byte 0x00"));
  EXPECT_TRUE(FailsAt(WriteGzip("b.clf.gz", "FLASER 3 1 1 1\x01\x02\x03\n"), 1, "binary data: byte 0x01"));
}

TEST(CarmenReaderTest, OverlongLineIsAnError) {
  CarmenReaderOptions options;
  options.max_line_bytes = 100;
  const std::string text = Flaser(3, "1.0") + Flaser(30, "2.0");
  EXPECT_TRUE(FailsAt(WriteText("log.clf", text), 2, "line longer than 100 bytes", options));
  // Longer than one read buffer too, with the default limit lowered below the line.
  options.max_line_bytes = 9000;
  EXPECT_TRUE(FailsAt(WriteText("log.clf", Flaser(3000, "1.0")), 1, "line longer than 9000 bytes", options));
}

TEST(CarmenReaderTest, UnreadableEmptyAndScanlessFilesAreErrors) {
  const std::string missing = testing::MakeTempDir() + "/missing.clf";
  try {
    CarmenReader reader(missing);
    FAIL() << "no InputError";
  } catch (const InputError& error) {
    EXPECT_EQ(error.line(), 0u);
    EXPECT_THAT(error.message(), HasSubstr("cannot open"));
  }
  EXPECT_TRUE(FailsAt(testing::MakeTempDir(), 0, "cannot read"));  // a directory
  EXPECT_TRUE(FailsAt(WriteText("empty.clf", ""), 0, "empty file"));
  EXPECT_TRUE(FailsAt(WriteGzip("empty.clf.gz", ""), 0, "empty file"));
  EXPECT_TRUE(FailsAt(WriteText("comments.clf", "# only\n\nPARAM a b\n"), 0, "no laser scans of laser 1"));
  EXPECT_TRUE(FailsAt(WriteText("rear.clf", Flaser("RLASER", 3, "1", "0 0 0 0 0 0", "1.0")), 0, "no laser scans"));
}

TEST(CarmenReaderTest, TruncatedGzipIsAnError) {
  std::string text;
  for (int i = 0; i < 200; ++i) text += Flaser(180, std::to_string(i) + ".0");
  const std::string whole = WriteGzip("whole.clf.gz", text);
  std::ifstream in(whole, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string cut = WriteText("cut.clf.gz", bytes.substr(0, bytes.size() / 2));
  try {
    ReadAll(cut);
    FAIL() << "no InputError";
  } catch (const InputError& error) {
    EXPECT_GT(error.line(), 1u);
    EXPECT_THAT(error.message(), HasSubstr("corrupt gzip data"));
  }
}

TEST(CarmenReaderTest, InvalidOptionsAreRejected) {
  const std::string path = WriteText("log.clf", Flaser(3, "1.0"));
  CarmenReaderOptions options;
  options.laser_id = 5;
  EXPECT_THROW({ CarmenReader reader(path, options); }, std::invalid_argument);
  options = {};
  options.no_return_range_meters = 0.0;
  EXPECT_THROW({ CarmenReader reader(path, options); }, std::invalid_argument);
}

// ---- The real logs.

TEST(CarmenReaderTest, ReadsTheHeadOfTheAcesLog) {
  const auto result = ReadAll(testing::FixtureDir() + "/carmen/aces_head.clf");
  ASSERT_EQ(result.frames.size(), 8u);
  EXPECT_EQ(result.stats.lines, 30u);
  EXPECT_EQ(result.stats.comments, 9u);
  EXPECT_EQ(result.stats.params, 4u);
  EXPECT_EQ(result.stats.odometry_messages, 9u);
  const Frame& first = result.frames[0];
  EXPECT_EQ(first.timestamp, "70.289900");
  EXPECT_DOUBLE_EQ(first.time_seconds, 70.2899);
  ASSERT_EQ(first.scan.ranges_meters.size(), 180u);
  EXPECT_FLOAT_EQ(first.scan.ranges_meters[0], 46.56f);
  EXPECT_FLOAT_EQ(first.scan.ranges_meters[179], 6.36f);
  EXPECT_TRUE(testing::PosesNear(Pose2(-0.000602, 0.012727, -1.570796), *first.odom_from_robot, 1e-12, 1e-12));
  EXPECT_TRUE(testing::PosesNear(Pose2(), first.robot_from_laser, 0, 0));  // offset 0.0
  EXPECT_EQ(result.frames[7].timestamp, "71.240099");
}

TEST(CarmenReaderRealDataTest, AcesFramesMatchTheRelations) {
  std::string path;
  RASLAM_REQUIRE_DATA("aces/aces.clf.gz", path);
  const auto result = ReadAll(path);
  ASSERT_EQ(result.frames.size(), 7374u);
  EXPECT_EQ(result.frames.front().timestamp, "70.289900");
  EXPECT_EQ(result.stats.frames, 7374u);
  EXPECT_EQ(result.stats.odometry_messages, 7375u);
  EXPECT_EQ(result.stats.params, 4u);
  EXPECT_EQ(result.stats.comments, 9u);
  EXPECT_EQ(result.stats.lines, 14762u);
  EXPECT_EQ(result.stats.skipped_unknown, 0u);
  EXPECT_EQ(result.stats.other_laser_scans, 0u);
  EXPECT_EQ(result.stats.time_regressions, 0u);
  std::set<std::string> timestamps;
  for (const Frame& frame : result.frames) {
    ASSERT_EQ(frame.scan.ranges_meters.size(), 180u);
    ASSERT_TRUE(frame.odom_from_robot.has_value());
    timestamps.insert(frame.timestamp);
  }
  EXPECT_EQ(timestamps.size(), 7374u);

  std::string relations_path;
  RASLAM_REQUIRE_DATA("aces/aces.relations", relations_path);
  const auto relations = ReadRelations(relations_path);
  ASSERT_EQ(relations.size(), 1279u);
  for (const Relation& relation : relations) {
    EXPECT_EQ(timestamps.count(relation.timestamp1), 1u) << relation.timestamp1;
    EXPECT_EQ(timestamps.count(relation.timestamp2), 1u) << relation.timestamp2;
  }
}

TEST(CarmenReaderRealDataTest, MitCsailHas361BeamsHalfADegreeApart) {
  std::string path;
  RASLAM_REQUIRE_DATA("mit-csail/mit-csail.clf.gz", path);
  const auto result = ReadAll(path);
  ASSERT_EQ(result.frames.size(), 1988u);
  EXPECT_EQ(result.stats.odometry_messages, 0u);
  EXPECT_EQ(result.stats.comments, 3u);
  for (const Frame& frame : result.frames) {
    ASSERT_EQ(frame.scan.ranges_meters.size(), 361u);
    ASSERT_TRUE(frame.odom_from_robot.has_value());  // from the FLASER odom fields
  }
  EXPECT_DOUBLE_EQ(result.frames[0].scan.angle_min_radians, -90 * kDegree);
  EXPECT_DOUBLE_EQ(result.frames[0].scan.angle_increment_radians, 0.5 * kDegree);
  EXPECT_EQ(result.frames[0].timestamp, "1134864629.895182");
  EXPECT_NEAR(result.frames[0].odom_from_robot->x(), 576.536523, 1e-9);
}

/// The backward steps of the FLASER ipc_timestamps (third field from the end) of a gzip log,
/// counted from the text by `gzip -dc`, apart from the reader: how many, and the largest.
std::pair<std::size_t, double> FlaserTimeRegressions(const std::string& path) {
  std::FILE* text = ::popen(("gzip -dc '" + path + "'").c_str(), "r");
  EXPECT_NE(text, nullptr);
  std::size_t count = 0;
  double largest = 0.0, previous = 0.0;
  bool seen = false;
  std::string line;
  for (int c; text != nullptr && (c = std::fgetc(text)) != EOF;) {
    if (c != '\n') {
      line.push_back(static_cast<char>(c));
      continue;
    }
    std::istringstream words(line);
    std::vector<std::string> fields{std::istream_iterator<std::string>(words), std::istream_iterator<std::string>()};
    line.clear();
    if (fields.size() < 3 || fields[0] != "FLASER") continue;
    const double t = std::stod(fields[fields.size() - 3]);
    if (seen && t < previous) {
      ++count;
      largest = std::max(largest, previous - t);
    }
    previous = t;
    seen = true;
  }
  if (text != nullptr) {
    EXPECT_EQ(::pclose(text), 0);
  }
  return {count, largest};
}

// Intel's FLASER lines (intel/README.md: 13631 scans, 26915 ODOM lines) step back in time now and
// then by less than a second: the reader keeps them and counts every step, as the text has them.
TEST(CarmenReaderRealDataTest, IntelReadsDespiteOutOfOrderTimestamps) {
  std::string path;
  RASLAM_REQUIRE_DATA("intel/intel.clf.gz", path);
  const auto result = ReadAll(path);
  EXPECT_EQ(result.frames.size(), 13631u);
  EXPECT_EQ(result.stats.odometry_messages, 26915u);
  const auto [regressions, largest_seconds] = FlaserTimeRegressions(path);
  std::printf("  %zu backward steps, the largest %.3f s\n", regressions, largest_seconds);
  EXPECT_GT(regressions, 0u);
  EXPECT_LT(largest_seconds, CarmenReaderOptions{}.max_time_regression_seconds);  // so none is an error
  EXPECT_EQ(result.stats.time_regressions, regressions);
  EXPECT_EQ(result.frames[0].scan.ranges_meters.size(), 180u);
}

}  // namespace
}  // namespace raslam::io
