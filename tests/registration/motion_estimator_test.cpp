#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "raslam/registration/motion_estimator.hpp"

namespace raslam::registration {
namespace {

// Without odometry the estimator predicts with the mean motion of the last frames. A loop
// closure that moves the previous pose (Frame::previous_belief_moved) moves the window with it:
// the correction is not motion. With an empty submap the prediction is the frame's increment.
TEST(MotionEstimator, TheVelocityWindowMovesWithALoopCorrection) {
  const auto submap = std::make_shared<LocalSubmap>();
  MotionEstimator estimator(ScanMatchOptions{}, OdometryNoiseOptions{}, OdometryGateOptions{}, submap);
  Pose2 pose;
  Frame frame;
  for (int i = 1; i <= 8; ++i) {
    frame = Frame{};
    frame.index = static_cast<std::size_t>(i);
    frame.time_seconds = 0.1 * i;
    frame.previous_time_seconds = 0.1 * (i - 1);
    frame.previous_map_from_robot = PoseGaussian{pose, Eigen::Matrix3d::Identity() * 1e-4};
    estimator.Estimate(frame);
    pose = pose * Pose2(0.1, 0.0, 0.0);  // the robot drives 0.1 m a frame
  }
  EXPECT_NEAR(frame.increment.mean.x(), 0.1, 1e-9);
  EXPECT_EQ(frame.motion_source, MotionSource::kPrediction);
  // A loop closure moves the last pose 2 m sideways and turns it by 0.3 rad.
  const Pose2 correction(0.5, 2.0, 0.3);
  frame = Frame{};
  frame.index = 9;
  frame.time_seconds = 0.9;
  frame.previous_time_seconds = 0.8;
  frame.previous_map_from_robot = PoseGaussian{correction * pose, Eigen::Matrix3d::Identity() * 1e-4};
  frame.previous_belief_moved = correction;
  estimator.Estimate(frame);
  EXPECT_NEAR(frame.increment.mean.x(), 0.1, 1e-9);
  EXPECT_NEAR(frame.increment.mean.y(), 0.0, 1e-9);
  EXPECT_NEAR(frame.increment.mean.theta(), 0.0, 1e-9);
}

// The gate: a reading faster than a robot drives is a jump and gives no increment; the next
// increment starts from it. A non-finite reading is dropped from the frame.
TEST(OdometryGate, DropsJumpsAndNonFiniteReadings) {
  OdometryGate gate(OdometryNoiseOptions{}, OdometryGateOptions{});
  Frame frame;
  const auto read = [&](double t, const Pose2& odom) {
    frame = Frame{};
    frame.time_seconds = t;
    frame.odom_from_robot = odom;
    gate.Read(frame);
  };
  read(0.0, Pose2(0.0, 0.0, 0.0));
  EXPECT_FALSE(frame.odometry_increment);  // nothing to be relative to
  read(0.2, Pose2(0.1, 0.0, 0.0));
  ASSERT_TRUE(frame.odometry_increment);
  EXPECT_NEAR(frame.odometry_increment->mean.x(), 0.1, 1e-12);
  read(0.4, Pose2(50.0, 0.0, 0.0));  // 250 m/s
  EXPECT_EQ(frame.odometry_fault, OdometryFault::kJump);
  EXPECT_FALSE(frame.odometry_increment);
  read(0.6, Pose2(50.2, 0.0, 0.0));
  ASSERT_TRUE(frame.odometry_increment);
  EXPECT_NEAR(frame.odometry_increment->mean.x(), 0.2, 1e-12);
  read(0.8, Pose2(std::nan(""), 0.0, 0.0));
  EXPECT_EQ(frame.odometry_fault, OdometryFault::kNonFinite);
  EXPECT_FALSE(frame.odom_from_robot);
}

TEST(MotionEstimator, RefusesBadOptionsNamingTheField) {
  ScanMatchOptions options;
  options.gap_seconds = 0.0;
  try {
    MotionEstimator(options, OdometryNoiseOptions{}, OdometryGateOptions{}, std::make_shared<LocalSubmap>());
    FAIL() << "accepted gap_seconds = 0";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("ScanMatchOptions.gap_seconds"), std::string::npos) << error.what();
  }
  EXPECT_THROW(MotionEstimator(ScanMatchOptions{}, OdometryNoiseOptions{}, OdometryGateOptions{}, nullptr),
               std::invalid_argument);
}

}  // namespace
}  // namespace raslam::registration
