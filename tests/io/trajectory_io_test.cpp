#include "raslam/io/trajectory_io.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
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

constexpr double kPi = 3.14159265358979323846;

template <typename Read>
::testing::AssertionResult FailsAt(Read read, const std::string& text, std::size_t line, const std::string& message) {
  const std::string path = WriteText("file.txt", text);
  try {
    read(path);
  } catch (const InputError& error) {
    if (error.file() == path && error.line() == line && error.message().find(message) != std::string::npos) {
      return ::testing::AssertionSuccess();
    }
    return ::testing::AssertionFailure() << "expected line " << line << " with '" << message
                                         << "', got: " << error.what();
  }
  return ::testing::AssertionFailure() << "no InputError";
}

TEST(TrajectoryIoTest, TumRoundTripKeepsTimestampTextAndPoses) {
  const Trajectory trajectory = {
      {"70.289900", 70.2899, Pose2(1.25, -3.5, 0.3)},
      {"976052857.337284", 976052857.337284, Pose2(576.536523, 0.106594, -2.255213)},
      {"1e3", 1000.0, Pose2(0.0, 0.0, kPi)},
      {"5", 5.0, Pose2(-0.000001, 12345.678901, -kPi + 1e-6)},
  };
  const std::string path = testing::MakeTempDir() + "/trajectory.tum";
  WriteTum(path, trajectory);
  const Trajectory read = ReadTum(path);
  ASSERT_EQ(read.size(), trajectory.size());
  for (std::size_t i = 0; i < read.size(); ++i) {
    EXPECT_EQ(read[i].timestamp, trajectory[i].timestamp);
    EXPECT_DOUBLE_EQ(read[i].time_seconds, trajectory[i].time_seconds);
    EXPECT_TRUE(testing::PosesNear(trajectory[i].pose, read[i].pose, 1e-6, 1e-8));
  }
}

TEST(TrajectoryIoTest, TumLinesHoldAQuaternionAboutZ) {
  const std::string path = testing::MakeTempDir() + "/trajectory.tum";
  WriteTum(path, {{"1.5", 1.5, Pose2(1.0, -2.0, kPi / 2)}, {"2.5", 2.5, Pose2(0.1234567, 0, 0)}});
  EXPECT_EQ(ReadText(path),
            "1.5 1.000000 -2.000000 0.000000 0.000000 0.000000 0.707106781 0.707106781\n"
            "2.5 0.123457 0.000000 0.000000 0.000000 0.000000 0.000000000 1.000000000\n");
}

TEST(TrajectoryIoTest, ReadTumTakesTheYawOfAnyQuaternion) {
  // Unnormalised quaternion for 120 degrees about z, comments and blank lines between.
  const double half = kPi / 3;
  std::ostringstream text;
  text.precision(12);
  text << "# timestamp x y z qx qy qz qw\n\n"
       << "10 1 2 0.5 0 0 " << 2 * std::sin(half) << ' ' << 2 * std::cos(half) << "\r\n";
  const Trajectory read = ReadTum(WriteText("file.txt", text.str()));
  ASSERT_EQ(read.size(), 1u);
  EXPECT_EQ(read[0].timestamp, "10");
  EXPECT_TRUE(testing::PosesNear(Pose2(1, 2, 2 * kPi / 3), read[0].pose, 1e-12, 1e-9));
}

TEST(TrajectoryIoTest, ReadTumErrorsNameTheLine) {
  EXPECT_TRUE(FailsAt(ReadTum, "1 0 0 0 0 0 0 1\n# c\n2 0 0 0 0 0 1\n", 3,
                      "expected 8 fields (timestamp x y z qx qy qz qw), found 7"));
  EXPECT_TRUE(FailsAt(ReadTum, "1 0 0 0 0 0 0 1 9\n", 1, "expected 8 fields"));
  EXPECT_TRUE(FailsAt(ReadTum, "1 0 0 0 0 0 0 1\n2 0 y 0 0 0 0 1\n", 2, "y is not a number: 'y'"));
  EXPECT_TRUE(FailsAt(ReadTum, "t 0 0 0 0 0 0 1\n", 1, "timestamp is not a number: 't'"));
  EXPECT_TRUE(FailsAt(ReadTum, "1 nan 0 0 0 0 0 1\n", 1, "x is not finite: 'nan'"));
  EXPECT_TRUE(FailsAt(ReadTum, "1 0 0 0 0 0 0 0\n", 1, "zero quaternion"));
  EXPECT_TRUE(FailsAt(ReadTum, "", 0, "no poses"));
  EXPECT_TRUE(FailsAt(ReadTum, "# only a comment\n", 0, "no poses"));
  EXPECT_THROW(ReadTum(testing::MakeTempDir() + "/missing.tum"), InputError);
}

TEST(TrajectoryIoTest, WriteTumRejectsWhatItCannotWrite) {
  const std::string dir = testing::MakeTempDir();
  EXPECT_THROW(WriteTum(dir + "/a.tum", {{"1 2", 1.0, Pose2()}}), OutputError);
  EXPECT_THROW(WriteTum(dir + "/b.tum", {{"", 1.0, Pose2()}}), OutputError);
  EXPECT_THROW(WriteTum(dir + "/c.tum", {{"1", 1.0, Pose2(NAN, 0, 0)}}), OutputError);
  EXPECT_THROW(WriteTum(dir + "/no/such/dir/d.tum", {{"1", 1.0, Pose2()}}), OutputError);
  EXPECT_TRUE(std::filesystem::is_empty(dir));
}

// Found by fuzz/tum_fuzzer.cpp: a pose whose x needs more than 64 characters in fixed notation
// (6.7e93) made WriteTum throw std::logic_error.
TEST(TrajectoryIoTest, TumRoundTripKeepsTheLargestPoses) {
  const double largest = std::numeric_limits<double>::max();
  const Trajectory trajectory = {{"1", 1.0, Pose2(6.666e93, -largest, 0.5)}, {"2", 2.0, Pose2(largest, 1e-300, 0.0)}};
  const std::string path = testing::MakeTempDir() + "/trajectory.tum";
  WriteTum(path, trajectory);
  const Trajectory read = ReadTum(path);
  ASSERT_EQ(read.size(), 2u);
  EXPECT_EQ(read[0].pose.x(), 6.666e93);
  EXPECT_EQ(read[0].pose.y(), -largest);
  EXPECT_EQ(read[1].pose.x(), largest);
  EXPECT_EQ(read[1].pose.y(), 0.0);  // six decimals
}

TEST(TrajectoryIoTest, ReadRelationsKeepsTimestampText) {
  const auto relations =
      ReadRelations(WriteText("file.txt",
                              "# t1 t2 x y z roll pitch yaw\n"
                              "90.239599 90.719599 0.422330 -0.000750 0.000000 0.000000 0.000000 0.017260\n"
                              "\n"
                              "90.719599 91.321399 0.213430 -0.014750 0.000000 -0.000000 0.000000 -0.405780\n"));
  ASSERT_EQ(relations.size(), 2u);
  EXPECT_EQ(relations[0].timestamp1, "90.239599");
  EXPECT_EQ(relations[0].timestamp2, "90.719599");
  EXPECT_TRUE(testing::PosesNear(Pose2(0.422330, -0.000750, 0.017260), relations[0].first_from_second, 1e-12, 1e-12));
  EXPECT_EQ(relations[1].timestamp1, "90.719599");
  EXPECT_TRUE(testing::PosesNear(Pose2(0.213430, -0.014750, -0.405780), relations[1].first_from_second, 1e-12, 1e-12));
}

TEST(TrajectoryIoTest, ReadRelationsErrorsNameTheLine) {
  const std::string good = "1 2 0.1 0.2 0 0 0 0.3\n";
  EXPECT_TRUE(FailsAt(ReadRelations, good + "1 2 0.1 0.2 0 0 0\n", 2,
                      "expected 8 fields (t1 t2 x y z roll pitch yaw), found 7"));
  EXPECT_TRUE(FailsAt(ReadRelations, good + good + "1 2 0.1 0.2 0 0 0 0.3 4\n", 3, "expected 8 fields"));
  EXPECT_TRUE(FailsAt(ReadRelations, "1 2 0.1 abc 0 0 0 0.3\n", 1, "y is not a number: 'abc'"));
  EXPECT_TRUE(FailsAt(ReadRelations, "1 x2 0.1 0.2 0 0 0 0.3\n", 1, "t2 is not a number"));
  EXPECT_TRUE(FailsAt(ReadRelations, good + "1 2 0.1 0.2 0 0 0 nan\n", 2, "yaw is not finite: 'nan'"));
  EXPECT_TRUE(FailsAt(ReadRelations, "1 2 0.1 0.2 0.5 0 0 0.3\n", 1, "not a planar relation"));
  EXPECT_TRUE(FailsAt(ReadRelations, "1 2 0.1 0.2 0 0.01 0 0.3\n", 1, "not a planar relation"));
  EXPECT_TRUE(FailsAt(ReadRelations, "# x\n1 2 0.1 0.2 0 0 -0.2 0.3\n", 2, "not a planar relation"));
  EXPECT_TRUE(FailsAt(ReadRelations, "", 0, "no relations"));
  EXPECT_TRUE(FailsAt(ReadRelations, "\n# nothing\n", 0, "no relations"));
  try {
    ReadRelations(testing::MakeTempDir() + "/missing.relations");
    FAIL() << "no InputError";
  } catch (const InputError& error) {
    EXPECT_EQ(error.line(), 0u);
    EXPECT_THAT(error.message(), HasSubstr("cannot open"));
  }
}

TEST(WriteRelations, WritesWhatReadRelationsReadsBack) {
  const std::vector<Relation> relations = {{"100.000000", "101.000000", Pose2(0.123456789, -2.5, 0.25)},
                                           {"100.5", "190.25", Pose2(-31.0, 1e-9, -3.0)}};
  const std::string path = testing::MakeTempDir() + "/relations.txt";
  WriteRelations(path, relations);
  const std::vector<Relation> back = ReadRelations(path);
  ASSERT_EQ(back.size(), relations.size());
  for (std::size_t i = 0; i < back.size(); ++i) {
    EXPECT_EQ(back[i].timestamp1, relations[i].timestamp1);
    EXPECT_EQ(back[i].timestamp2, relations[i].timestamp2);
    EXPECT_TRUE(testing::PosesNear(back[i].first_from_second, relations[i].first_from_second, 1e-9, 1e-9));
  }
}

TEST(WriteRelations, RefusesATimestampThatIsNotOneFieldAndANonFiniteRelation) {
  const std::string dir = testing::MakeTempDir();
  EXPECT_THROW(WriteRelations(dir + "/a.txt", {{"1 2", "3", Pose2()}}), OutputError);
  EXPECT_THROW(WriteRelations(dir + "/b.txt", {{"1", "#3", Pose2()}}), OutputError);
  EXPECT_THROW(WriteRelations(dir + "/c.txt", {{"1", "3", Pose2(std::nan(""), 0.0, 0.0)}}), OutputError);
  EXPECT_TRUE(std::filesystem::is_empty(dir));
}

}  // namespace
}  // namespace raslam::io
