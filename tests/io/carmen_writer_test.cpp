#include "raslam/io/carmen_writer.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "raslam/core/errors.hpp"
#include "raslam/io/carmen_reader.hpp"
#include "test_support.hpp"

namespace raslam::io {
namespace {

constexpr double kMaximumRangeMeters = 30.0;

// 50 frames of a 181-beam laser mounted 0.2 m ahead of the robot, ranges spread over (0, 40) m
// (those beyond 30 m are no-returns), odometry along a curve, stamps 0.025 s apart.
std::vector<Frame> Frames(bool with_odometry) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> range(0.01f, 40.0f);
  std::vector<Frame> frames;
  for (std::size_t k = 0; k < 50; ++k) {
    Frame frame;
    frame.index = k;
    frame.time_seconds = 1000.0 + 0.025 * static_cast<double>(k);
    char stamp[32];
    std::snprintf(stamp, sizeof stamp, "%.6f", frame.time_seconds);
    frame.timestamp = stamp;
    frame.scan.angle_min_radians = -M_PI / 2.0;
    frame.scan.angle_increment_radians = M_PI / 180.0;
    for (int i = 0; i < 181; ++i) frame.scan.ranges_meters.push_back(range(rng));
    frame.scan.ranges_meters[7] = 0.0f;  // a failed reading
    frame.robot_from_laser = Pose2(0.2, 0.0, 0.0);
    if (with_odometry) frame.odom_from_robot = Pose2(0.1 * k, 0.002 * k * k, 0.03 * k);
    frames.push_back(frame);
  }
  return frames;
}

std::string WriteLog(const std::vector<Frame>& frames) {
  const std::string path = testing::MakeTempDir() + "/log.clf";
  CarmenLogWriter writer(path, kMaximumRangeMeters);
  for (const Frame& frame : frames) writer.Write(frame);
  writer.Commit();
  return path;
}

std::vector<Frame> ReadLog(const std::string& path, bool use_odometry) {
  CarmenReaderOptions options;
  options.use_odometry = use_odometry;
  CarmenReader reader(path, options);
  std::vector<Frame> frames;
  Frame frame;
  while (reader.Next(frame)) frames.push_back(frame);
  return frames;
}

TEST(CarmenLogWriter, WritesWhatTheReaderReadsBack) {
  const std::vector<Frame> written = Frames(true);
  const std::vector<Frame> read = ReadLog(WriteLog(written), true);
  ASSERT_EQ(read.size(), written.size());
  for (std::size_t k = 0; k < read.size(); ++k) {
    EXPECT_EQ(read[k].timestamp, written[k].timestamp);
    EXPECT_DOUBLE_EQ(read[k].time_seconds, written[k].time_seconds);
    EXPECT_NEAR(read[k].scan.angle_min_radians, -M_PI / 2.0, 1e-9);
    EXPECT_NEAR(read[k].scan.angle_increment_radians, M_PI / 180.0, 1e-9);
    // ROBOTLASER1 says the maximum range: it is the no-return range of the scan read back.
    EXPECT_EQ(read[k].scan.no_return_range_meters, kMaximumRangeMeters);
    ASSERT_EQ(read[k].scan.ranges_meters.size(), 181u);
    for (std::size_t i = 0; i < 181; ++i) {
      const float range = written[k].scan.ranges_meters[i];
      const float back = read[k].scan.ranges_meters[i];
      if (range >= kMaximumRangeMeters) {
        EXPECT_EQ(back, static_cast<float>(kMaximumRangeMeters));
      } else {
        EXPECT_NEAR(back, range, 0.0005 + 1e-6) << "frame " << k << " beam " << i;
      }
    }
    ASSERT_TRUE(read[k].odom_from_robot.has_value());
    EXPECT_TRUE(testing::PosesNear(*read[k].odom_from_robot, *written[k].odom_from_robot, 1e-6, 1e-6));
    EXPECT_TRUE(testing::PosesNear(read[k].robot_from_laser, written[k].robot_from_laser, 1e-5, 1e-5));
  }
}

TEST(CarmenLogWriter, FramesWithoutOdometryAreWrittenAtTheOriginAndReadWithOdometryOff) {
  const std::vector<Frame> written = Frames(false);
  const std::string path = WriteLog(written);
  const std::vector<Frame> with = ReadLog(path, true);
  ASSERT_EQ(with.size(), written.size());
  EXPECT_TRUE(testing::PosesNear(*with.back().odom_from_robot, Pose2(), 0.0, 0.0));
  const std::vector<Frame> without = ReadLog(path, false);
  ASSERT_EQ(without.size(), written.size());
  EXPECT_FALSE(without.front().odom_from_robot.has_value());
}

TEST(CarmenLogWriter, RefusesWhatCannotBeWrittenAndLeavesNoFile) {
  const std::string dir = testing::MakeTempDir();
  const std::string path = dir + "/log.clf";
  std::vector<Frame> frames = Frames(true);
  {
    CarmenLogWriter writer(path, kMaximumRangeMeters);
    writer.Write(frames[0]);
    frames[1].timestamp = "12 34";
    EXPECT_THROW(writer.Write(frames[1]), OutputError);
    frames[2].scan.ranges_meters[3] = std::nanf("");
    EXPECT_THROW(writer.Write(frames[2]), OutputError);
    frames[3].odom_from_robot = Pose2(std::nan(""), 0.0, 0.0);
    EXPECT_THROW(writer.Write(frames[3]), OutputError);
  }  // not committed
  EXPECT_TRUE(std::filesystem::is_empty(dir));
  EXPECT_THROW(CarmenLogWriter(path, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace raslam::io
