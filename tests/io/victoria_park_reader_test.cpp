#include "raslam/io/victoria_park_reader.hpp"

#include <zlib.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "raslam/core/errors.hpp"
#include "test_support.hpp"

namespace raslam::io {
namespace {

using ::testing::HasSubstr;

constexpr double kPi = 3.14159265358979323846;
// The real files' offset: aa3 time − derived-file time (the first GPS fix, aa3 20.967 s).
constexpr long long kOffsetMillis = 20967;

struct Sample {
  long long time_ms;
  double speed;
  double steering;
};

struct Tree {
  double time_s;  // in the derived files' base
  double range;
  double bearing;  // raw: 0 = right
  double diameter;
};

void WriteFile(const std::string& path, const std::string& text) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

// A data folder as the real one is laid out: aa3_dr (plain text under its .gz name: zlib reads
// both), its copy rfsslam_inputs.dat re-based by `offset_ms` and rounded as the real one, and
// the detections.
std::string WriteFolder(const std::vector<Sample>& samples, const std::vector<Tree>& trees,
                        long long offset_ms = kOffsetMillis) {
  const std::string folder = testing::MakeTempDir();
  std::string dr = "# time_ms speed steering\n";
  std::string inputs;
  char line[160];
  for (const Sample& s : samples) {
    std::snprintf(line, sizeof line, "%lld %.17g %.17g\n", s.time_ms, s.speed, s.steering);
    dr += line;
    std::snprintf(line, sizeof line, "%10.3f %10.3f %10.4f\n", static_cast<double>(s.time_ms - offset_ms) / 1000.0,
                  s.speed, s.steering);
    inputs += line;
  }
  std::string measurements;
  for (const Tree& t : trees) {
    std::snprintf(line, sizeof line, "%10.3f %10.5f %10.5f %10.5f\n", t.time_s, t.range, t.bearing, t.diameter);
    measurements += line;
  }
  WriteFile(folder + "/original_mat/aa3_dr.txt.gz", dr);
  WriteFile(folder + "/derived/rfsslam_inputs.dat.gz", inputs);
  WriteFile(folder + "/derived/rfsslam_measurements.dat.gz", measurements);
  return folder;
}

// 40 Hz samples from `first_ms` to `last_ms` at constant speed and steering.
std::vector<Sample> Constant(long long first_ms, long long last_ms, double speed, double steering) {
  std::vector<Sample> samples;
  for (long long t = first_ms; t <= last_ms; t += 25) samples.push_back({t, speed, steering});
  return samples;
}

std::vector<Frame> ReadAll(VictoriaParkReader& reader) {
  std::vector<Frame> frames;
  Frame frame;
  while (reader.Next(frame)) frames.push_back(frame);
  return frames;
}

std::vector<Frame> ReadAll(const std::string& folder, const VictoriaParkReaderOptions& options = {}) {
  VictoriaParkReader reader(folder, options);
  return ReadAll(reader);
}

// Reads the whole folder expecting an InputError in `file` at `line` whose message has `text`.
::testing::AssertionResult FailsAt(const std::string& folder, const std::string& file, std::size_t line,
                                   const std::string& text) {
  try {
    ReadAll(folder);
  } catch (const InputError& error) {
    if (error.file() != folder + "/" + file || error.line() != line ||
        error.message().find(text) == std::string::npos) {
      return ::testing::AssertionFailure()
             << "expected " << file << ":" << line << " with '" << text << "', got: " << error.what();
    }
    return ::testing::AssertionSuccess() << error.what();
  }
  return ::testing::AssertionFailure() << "no InputError";
}

TEST(VictoriaParkReaderTest, StampsFramesInAa3TimeFromTheInputsOffset) {
  // The real files' first lines: aa3_dr starts at 21940 ms, inputs.dat at 0.973 s, the first
  // scan at 0.852 s: aa3 21.819 s, before the first dead-reckoning sample.
  const std::string folder =
      WriteFolder(Constant(21940, 22990, 0.0, 0.0),
                  {{0.852, 10.0, kPi / 2, 0.2}, {0.852, 12.0, kPi / 3, 0.3}, {1.066, 10.0, kPi / 2, 0.2}});
  VictoriaParkReader reader(folder);
  EXPECT_DOUBLE_EQ(reader.stats().time_offset_seconds, 20.967);
  const std::vector<Frame> frames = ReadAll(reader);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].index, 0u);
  EXPECT_EQ(frames[0].timestamp, "21.819");
  EXPECT_DOUBLE_EQ(frames[0].time_seconds, 21.819);
  EXPECT_EQ(frames[0].features.size(), 2u);
  EXPECT_EQ(frames[1].index, 1u);
  EXPECT_EQ(frames[1].timestamp, "22.033");
  EXPECT_DOUBLE_EQ(frames[1].time_seconds, 22.033);
  EXPECT_TRUE(frames[0].scan.ranges_meters.empty());
  EXPECT_EQ(reader.stats().frames, 2u);
  EXPECT_EQ(reader.stats().detections, 3u);
  EXPECT_EQ(reader.stats().frames_before_odometry, 1u);
  EXPECT_EQ(reader.stats().odometry_samples, 43u);  // all of them, read to check the inputs
  ASSERT_TRUE(frames[0].odom_from_robot.has_value());
  EXPECT_TRUE(testing::PosesNear(Pose2(), *frames[0].odom_from_robot, 0, 0));

  // The offset is the data's, not a constant: inputs written as aa3 time − 5 s (from 16.940 s)
  // put the scan of 0.852 s at 5.852 s.
  VictoriaParkReader shifted(WriteFolder(Constant(21940, 22990, 0.0, 0.0), {{0.852, 10.0, kPi / 2, 0.2}}, 5000));
  EXPECT_DOUBLE_EQ(shifted.stats().time_offset_seconds, 5.0);
  const std::vector<Frame> shifted_frames = ReadAll(shifted);
  ASSERT_EQ(shifted_frames.size(), 1u);
  EXPECT_EQ(shifted_frames[0].timestamp, "5.852");
}

TEST(VictoriaParkReaderTest, TreeStraightAheadIsAheadOfTheLaser) {
  // Raw bearing π/2 is straight ahead; 0 is to the right, π to the left.
  const std::string folder = WriteFolder(Constant(21940, 22000, 0.0, 0.0),
                                         {{1.0, 10.0, kPi / 2, 0.4}, {1.0, 5.0, 0.0, 0.2}, {1.0, 6.0, kPi, 0.2}});
  const std::vector<Frame> frames = ReadAll(folder);
  ASSERT_EQ(frames.size(), 1u);
  ASSERT_EQ(frames[0].features.size(), 3u);
  // The laser: L + a = 2.83 + 0.95 m ahead of the rear axle, b = 0.5 m to the left.
  EXPECT_TRUE(testing::PosesNear(Pose2(3.78, 0.5, 0.0), frames[0].robot_from_laser, 1e-12, 0));
  const FeatureObservation& ahead = frames[0].features[0];
  EXPECT_NEAR(ahead.bearing_radians, 0.0, 1e-5);  // printed to 5 decimals
  EXPECT_DOUBLE_EQ(ahead.range_meters, 10.0);
  EXPECT_DOUBLE_EQ(ahead.radius_meters, 0.2);
  EXPECT_NEAR(ahead.center_robot.x(), 13.78, 1e-4);
  EXPECT_NEAR(ahead.center_robot.y(), 0.5, 1e-4);
  const FeatureObservation& right = frames[0].features[1];
  EXPECT_NEAR(right.bearing_radians, -kPi / 2, 1e-12);
  EXPECT_NEAR(right.center_robot.x(), 3.78, 1e-9);
  EXPECT_NEAR(right.center_robot.y(), 0.5 - 5.0, 1e-9);
  const FeatureObservation& left = frames[0].features[2];
  EXPECT_NEAR(left.bearing_radians, kPi / 2, 1e-5);
  EXPECT_NEAR(left.center_robot.x(), 3.78, 1e-4);
  EXPECT_NEAR(left.center_robot.y(), 0.5 + 6.0, 1e-4);
}

TEST(VictoriaParkReaderTest, FeatureCovarianceIsThePolarNoiseThroughTheNumericJacobian) {
  VictoriaParkReaderOptions options;
  options.range_stddev_meters = 0.3;
  options.bearing_stddev_radians = 0.02;
  const double range = 20.0;
  const double raw_bearing = 2.1;
  const std::string folder = WriteFolder(Constant(21940, 22000, 0.0, 0.0), {{1.0, range, raw_bearing, 0.3}});
  const std::vector<Frame> frames = ReadAll(folder, options);
  ASSERT_EQ(frames.size(), 1u);
  const FeatureObservation& feature = frames[0].features.at(0);

  // center_robot as a function of (range, centred bearing), differentiated numerically.
  const Pose2 robot_from_laser = frames[0].robot_from_laser;
  const auto center = [&](double r, double b) {
    return robot_from_laser * Eigen::Vector2d(r * std::cos(b), r * std::sin(b));
  };
  const double b = raw_bearing - kPi / 2;
  EXPECT_LT((center(range, b) - feature.center_robot).norm(), 1e-12);
  const double h = 1e-6;
  Eigen::Matrix2d jacobian;
  jacobian.col(0) = (center(range + h, b) - center(range - h, b)) / (2 * h);
  jacobian.col(1) = (center(range, b + h) - center(range, b - h)) / (2 * h);
  const Eigen::Matrix2d expected =
      jacobian * Eigen::Vector2d(0.3 * 0.3, 0.02 * 0.02).asDiagonal() * jacobian.transpose();
  EXPECT_LT((feature.covariance - expected).norm(), 1e-7 * expected.norm()) << feature.covariance << "\nvs\n"
                                                                            << expected;
  // Along the beam the variance is σr², across it (r σβ)².
  const Eigen::Vector2d along(std::cos(b), std::sin(b));
  const Eigen::Vector2d across(-std::sin(b), std::cos(b));
  EXPECT_NEAR(along.dot(feature.covariance * along), 0.09, 1e-9);
  EXPECT_NEAR(across.dot(feature.covariance * across), std::pow(range * 0.02, 2), 1e-9);
}

TEST(VictoriaParkReaderTest, StraightDriveAdvancesBySpeedTimesTime) {
  // 2 m/s from aa3 22.000 s, no steering: at a frame at 23.010 s the car has driven 1.01 s
  // (the last 10 ms a partial step) = 2.02 m.
  const std::string folder = WriteFolder(Constant(22000, 24000, 2.0, 0.0), {{23.010 - 20.967, 10.0, kPi / 2, 0.2}});
  VictoriaParkReader reader(folder);
  const std::vector<Frame> frames = ReadAll(reader);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].timestamp, "23.010");
  ASSERT_TRUE(frames[0].odom_from_robot.has_value());
  EXPECT_TRUE(testing::PosesNear(Pose2(2.02, 0.0, 0.0), *frames[0].odom_from_robot, 1e-9, 1e-12));
  EXPECT_NEAR(reader.stats().odometry_path_meters, 2.02, 1e-9);
}

TEST(VictoriaParkReaderTest, ConstantSteeringDrivesTheAckermannArc) {
  // Encoder speed v_e = 3 m/s on the left rear wheel, steering α = 0.2 rad held from 22.000 s.
  // Rear-axle centre: v = v_e / (1 − tan α · H / L), curvature κ = tan α / L. After t = 2.007 s
  // (80 whole steps and a 7 ms partial one) the heading is φ = v t κ and the position
  // (sin φ / κ, (1 − cos φ) / κ): a circle, whatever the step size.
  const double alpha = 0.2;
  const double kappa = std::tan(alpha) / 2.83;
  const double v = 3.0 / (1.0 - std::tan(alpha) * 0.76 / 2.83);
  const double t = 2.007;
  const double phi = v * t * kappa;
  const std::string folder =
      WriteFolder(Constant(22000, 25000, 3.0, alpha), {{(24007 - kOffsetMillis) / 1000.0, 10.0, 1.0, 0.2}});
  VictoriaParkReader reader(folder);
  const std::vector<Frame> frames = ReadAll(reader);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].timestamp, "24.007");
  ASSERT_TRUE(frames[0].odom_from_robot.has_value());
  EXPECT_TRUE(testing::PosesNear(Pose2(std::sin(phi) / kappa, (1 - std::cos(phi)) / kappa, phi),
                                 *frames[0].odom_from_robot, 1e-9, 1e-12));
  EXPECT_GT(phi, 0.3);  // a real arc, turning left
  EXPECT_NEAR(reader.stats().odometry_path_meters, v * t, 1e-9);
}

TEST(VictoriaParkReaderTest, EncoderOnTheRightWheelTurnsTheOtherFactor) {
  // With the encoder on the right (H < 0) a left turn makes the encoder wheel the outer one:
  // the centre is slower than it.
  VictoriaParkReaderOptions options;
  options.encoder_left_of_center_meters = -0.76;
  const double alpha = 0.2;
  const double v = 3.0 / (1.0 + std::tan(alpha) * 0.76 / 2.83);
  const std::string folder =
      WriteFolder(Constant(22000, 25000, 3.0, alpha), {{(23000 - kOffsetMillis) / 1000.0, 10.0, 1.0, 0.2}});
  VictoriaParkReader reader(folder, options);
  ReadAll(reader);
  EXPECT_NEAR(reader.stats().odometry_path_meters, v * 1.0, 1e-9);
  EXPECT_LT(reader.stats().odometry_path_meters, 3.0);
}

TEST(VictoriaParkReaderTest, ControlsHoldUntilTheNextSample) {
  // 1 m/s for one step, then 3 m/s: at 22.035 s the car has driven 0.025 + 0.030 m.
  std::vector<Sample> samples = {{22000, 1.0, 0.0}, {22025, 3.0, 0.0}, {22050, 0.0, 0.0}};
  const std::string folder = WriteFolder(
      samples, {{(22035 - kOffsetMillis) / 1000.0, 9.0, 1.5, 0.1}, {(22100 - kOffsetMillis) / 1000.0, 9.0, 1.5, 0.1}});
  VictoriaParkReader reader(folder);
  const std::vector<Frame> frames = ReadAll(reader);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_TRUE(testing::PosesNear(Pose2(0.055, 0, 0), *frames[0].odom_from_robot, 1e-12, 0));
  // After the last sample its controls hold (0 m/s here): 0.025 + 0.075 m.
  EXPECT_TRUE(testing::PosesNear(Pose2(0.1, 0, 0), *frames[1].odom_from_robot, 1e-12, 0));
  EXPECT_EQ(reader.stats().frames_after_odometry, 1u);
}

TEST(VictoriaParkReaderTest, NoOdometryLeavesOdomEmpty) {
  VictoriaParkReaderOptions options;
  options.use_odometry = false;
  const std::string folder = WriteFolder(Constant(22000, 23000, 2.0, 0.1), {{1.5, 10.0, 1.0, 0.2}});
  const std::vector<Frame> frames = ReadAll(folder, options);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_FALSE(frames[0].odom_from_robot.has_value());
  EXPECT_EQ(frames[0].features.size(), 1u);
}

TEST(VictoriaParkReaderTest, MalformedMeasurementLineNamesFileAndLine) {
  const std::string folder = WriteFolder(Constant(22000, 23000, 0.0, 0.0),
                                         {{1.0, 10.0, 1.0, 0.2}, {1.2, 10.0, 1.0, 0.2}, {1.2, 11.0, 1.1, 0.2}});
  std::ofstream(folder + "/derived/rfsslam_measurements.dat.gz", std::ios::app) << "1.4 12.0 nonsense 0.2\n";
  EXPECT_TRUE(FailsAt(folder, "derived/rfsslam_measurements.dat.gz", 4, "bearing_rad is not a number: 'nonsense'"));
}

TEST(VictoriaParkReaderTest, MalformedDeadReckoningLineNamesFileAndLine) {
  const std::string folder = WriteFolder(Constant(22000, 22100, 0.0, 0.0), {{1.0, 10.0, 1.0, 0.2}});
  std::ofstream(folder + "/original_mat/aa3_dr.txt.gz", std::ios::app) << "22125 0.5\n";
  // Line 1 is the comment, 2 ... 6 the five samples.
  EXPECT_TRUE(FailsAt(folder, "original_mat/aa3_dr.txt.gz", 7, "expected 3 fields"));
}

TEST(VictoriaParkReaderTest, OutOfRangeDetectionsAreErrors) {
  // A good first line, then `line` as line 2.
  const auto folder_with = [](const std::string& line) {
    const std::string folder = WriteFolder(Constant(22000, 22100, 0.0, 0.0), {{1.0, 10.0, 1.0, 0.2}});
    std::ofstream(folder + "/derived/rfsslam_measurements.dat.gz", std::ios::app) << line;
    return folder;
  };
  const std::string file = "derived/rfsslam_measurements.dat.gz";
  EXPECT_TRUE(FailsAt(folder_with("1.0 0.0 1.0 0.2\n"), file, 2, "range 0.0 m is not positive"));
  EXPECT_TRUE(FailsAt(folder_with("1.0 5.0 3.5 0.2\n"), file, 2, "outside [0, pi]"));
  EXPECT_TRUE(FailsAt(folder_with("1.0 5.0 1.0 -0.1\n"), file, 2, "negative"));
  EXPECT_TRUE(FailsAt(folder_with("1.0005 5.0 1.0 0.1\n"), file, 2, "whole millisecond"));
  EXPECT_TRUE(FailsAt(folder_with("1.0 5.0 nan 0.1\n"), file, 2, "not finite"));
  EXPECT_TRUE(FailsAt(folder_with("1.0 5.0 1.0\n"), file, 2, "expected 4 fields"));
}

TEST(VictoriaParkReaderTest, MeasurementTimeGoingBackwardsIsAnError) {
  const std::string folder = WriteFolder(Constant(22000, 23000, 0.0, 0.0),
                                         {{1.0, 10.0, 1.0, 0.2}, {1.2, 10.0, 1.0, 0.2}, {1.1, 10.0, 1.0, 0.2}});
  EXPECT_TRUE(FailsAt(folder, "derived/rfsslam_measurements.dat.gz", 3, "time goes backwards"));
}

TEST(VictoriaParkReaderTest, DeadReckoningTimeGoingBackwardsIsAnError) {
  std::vector<Sample> samples = Constant(22000, 22100, 0.0, 0.0);
  samples.push_back({22050, 0.0, 0.0});
  const std::string folder = WriteFolder(samples, {{1.0, 10.0, 1.0, 0.2}});
  EXPECT_TRUE(FailsAt(folder, "original_mat/aa3_dr.txt.gz", 7, "time does not increase"));
}

TEST(VictoriaParkReaderTest, InputsThatDisagreeWithDeadReckoningAreAnError) {
  const std::string folder = WriteFolder(Constant(22000, 22100, 1.0, 0.0), {{1.0, 10.0, 1.0, 0.2}});
  // Line 3 of inputs.dat claims another speed than aa3_dr's third sample.
  std::string inputs = testing::ReadText(folder + "/derived/rfsslam_inputs.dat.gz");
  const std::size_t third = inputs.find('\n', inputs.find('\n') + 1) + 1;
  inputs.replace(inputs.find("1.000", third), 5, "1.100");
  WriteFile(folder + "/derived/rfsslam_inputs.dat.gz", inputs);
  EXPECT_TRUE(FailsAt(folder, "derived/rfsslam_inputs.dat.gz", 3, "are not aa3_dr's"));
}

// Found by fuzz/victoria_park_fuzzer.cpp: a first inputs time beyond the long long range made
// the time offset a signed overflow (undefined behaviour) instead of an error.
TEST(VictoriaParkReaderTest, InputsTimeOutOfRangeIsAnError) {
  const std::string folder = WriteFolder(Constant(22000, 22100, 1.0, 0.0), {{1.0, 10.0, 1.0, 0.2}});
  std::string inputs = testing::ReadText(folder + "/derived/rfsslam_inputs.dat.gz");
  inputs.replace(0, inputs.find(' ', inputs.find_first_not_of(' ')), "1e17");
  WriteFile(folder + "/derived/rfsslam_inputs.dat.gz", inputs);
  EXPECT_TRUE(FailsAt(folder, "derived/rfsslam_inputs.dat.gz", 1, "time_s is out of range: '1e17'"));
}

TEST(VictoriaParkReaderTest, InputsOfAnotherLengthAreAnError) {
  const std::string folder = WriteFolder(Constant(22000, 22100, 1.0, 0.0), {{1.0, 10.0, 1.0, 0.2}});
  std::ofstream(folder + "/derived/rfsslam_inputs.dat.gz", std::ios::app) << "     1.158      1.000     0.0000\n";
  EXPECT_TRUE(FailsAt(folder, "derived/rfsslam_inputs.dat.gz", 6, "more lines than"));
}

TEST(VictoriaParkReaderTest, MissingFileIsAnErrorAboutTheWholeFile) {
  const std::string folder = WriteFolder(Constant(22000, 22100, 0.0, 0.0), {{1.0, 10.0, 1.0, 0.2}});
  std::filesystem::remove(folder + "/derived/rfsslam_measurements.dat.gz");
  EXPECT_TRUE(FailsAt(folder, "derived/rfsslam_measurements.dat.gz", 0, "cannot open"));
}

TEST(VictoriaParkReaderTest, InvalidOptionsNameTheField) {
  const std::string folder = WriteFolder(Constant(22000, 22100, 0.0, 0.0), {{1.0, 10.0, 1.0, 0.2}});
  VictoriaParkReaderOptions options;
  options.wheelbase_meters = 0.0;
  try {
    VictoriaParkReader reader(folder, options);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("wheelbase_meters"));
  }
}

TEST(VictoriaParkReaderTest, FixtureFolderReadsAsTheRealFilesBegin) {
  // tests/data/victoria_park: the first lines of the real files (see its README).
  VictoriaParkReader reader(testing::FixtureDir() + "/victoria_park");
  const std::vector<Frame> frames = ReadAll(reader);
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(frames[0].timestamp, "21.819");
  EXPECT_EQ(frames[1].timestamp, "22.033");
  EXPECT_EQ(frames[2].timestamp, "22.246");
  EXPECT_EQ(frames[0].features.size(), 8u);
  EXPECT_EQ(frames[2].features.size(), 9u);
  EXPECT_DOUBLE_EQ(reader.stats().time_offset_seconds, 20.967);
  EXPECT_EQ(reader.stats().odometry_samples, 20u);
  // The first line: 0.852 20.46202 0.88575 0.35404, a tree 20.5 m away, 39 degrees right.
  const FeatureObservation& tree = frames[0].features[0];
  EXPECT_DOUBLE_EQ(tree.range_meters, 20.46202);
  EXPECT_NEAR(tree.bearing_radians, 0.88575 - kPi / 2, 1e-15);
  EXPECT_DOUBLE_EQ(tree.radius_meters, 0.35404 / 2);
  EXPECT_LT(tree.center_robot.y(), 0.0);
}

TEST(ReadVictoriaParkGpsTest, FixtureHoldsTheFirstFixes) {
  const auto fixes = ReadVictoriaParkGps(testing::FixtureDir() + "/victoria_park/original_mat/aa3_gpsx.txt.gz");
  ASSERT_EQ(fixes.size(), 10u);
  EXPECT_EQ(fixes[0].timestamp, "20.967");
  EXPECT_DOUBLE_EQ(fixes[0].position_meters.x(), -67.64927093982358);
  EXPECT_EQ(fixes[9].timestamp, "23.569");
}

TEST(ReadVictoriaParkGpsTest, ReadsFixesStampedInSeconds) {
  const std::string path =
      testing::WriteText("gps.txt", "# timeGps_ms Lo_m La_m\n20967 -67.5 -41.7\n21968 -67.7 -41.6\n");
  const auto fixes = ReadVictoriaParkGps(path);
  ASSERT_EQ(fixes.size(), 2u);
  EXPECT_EQ(fixes[0].timestamp, "20.967");
  EXPECT_DOUBLE_EQ(fixes[0].time_seconds, 20.967);
  EXPECT_DOUBLE_EQ(fixes[1].position_meters.x(), -67.7);
  EXPECT_DOUBLE_EQ(fixes[1].position_meters.y(), -41.6);
}

TEST(ReadVictoriaParkGpsTest, MalformedAndBackwardsLinesAreErrors) {
  const std::string bad = testing::WriteText("gps.txt", "20967 1 2\n21968 1 x\n");
  try {
    ReadVictoriaParkGps(bad);
    FAIL() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), bad);
    EXPECT_EQ(e.line(), 2u);
    EXPECT_THAT(e.message(), HasSubstr("La_m is not a number"));
  }
  const std::string backwards = testing::WriteText("gps.txt", "20967 1 2\n20000 1 2\n");
  try {
    ReadVictoriaParkGps(backwards);
    FAIL() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 2u);
    EXPECT_THAT(e.message(), HasSubstr("time does not increase"));
  }
  EXPECT_THROW(ReadVictoriaParkGps(testing::WriteText("gps.txt", "# nothing\n")), InputError);
}

TEST(VictoriaParkReaderTest, RealFolderHasAllScansAndTheDrivenDistance) {
  std::string folder;
  RASLAM_REQUIRE_DATA("victoria_park", folder);
  VictoriaParkReader reader(folder);
  Frame frame;
  std::size_t frames = 0;
  double first = 0.0;
  double last = 0.0;
  double previous = -1.0;
  while (reader.Next(frame)) {
    if (frames == 0) first = frame.time_seconds;
    EXPECT_GT(frame.time_seconds, previous);
    previous = last = frame.time_seconds;
    ++frames;
  }
  const VictoriaParkStats& stats = reader.stats();
  EXPECT_EQ(frames, 7230u);
  EXPECT_EQ(stats.frames, 7230u);
  EXPECT_EQ(stats.detections, 52974u);
  EXPECT_EQ(stats.odometry_samples, 61945u);
  EXPECT_DOUBLE_EQ(stats.time_offset_seconds, 20.967);
  EXPECT_DOUBLE_EQ(first, 21.819);
  EXPECT_NEAR(last - first, 1548.4, 0.1);
  EXPECT_NEAR(stats.odometry_path_meters, 4000.0, 100.0);
  EXPECT_EQ(stats.frames_before_odometry, 1u);  // 21.819 s, before the first sample (21.940 s)
  EXPECT_EQ(stats.frames_after_odometry, 0u);
}

TEST(ReadVictoriaParkGpsTest, RealFileHasAllFixes) {
  std::string path;
  RASLAM_REQUIRE_DATA("victoria_park/original_mat/aa3_gpsx.txt.gz", path);
  const auto fixes = ReadVictoriaParkGps(path);
  EXPECT_EQ(fixes.size(), 4466u);
  EXPECT_EQ(fixes.front().timestamp, "20.967");
}

}  // namespace
}  // namespace raslam::io
