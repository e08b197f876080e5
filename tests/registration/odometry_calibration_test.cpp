#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

#include "raslam/registration/odometry_calibration.hpp"

namespace raslam::registration {
namespace {

constexpr double kDegree = M_PI / 180.0;

// A wheel odometry with a translation scale, a rotation scale and a heading drift per metre, as
// raslam simulate makes it: the increment it reports for a true increment.
struct BiasedOdometry {
  double translation_scale = 1.01;
  double rotation_scale = 0.99;
  double drift_radians_per_meter = 0.5 * kDegree;
  Pose2 Of(const Pose2& truth) const {
    return Pose2(translation_scale * truth.x(), translation_scale * truth.y(),
                 rotation_scale * truth.theta() + drift_radians_per_meter * truth.translation().norm());
  }
};

// Spans of 2 m straight, then a 0.5 rad turn on the spot, the matches exact but for a few
// millimetres of noise: the spans MotionEstimator observes.
void Drive(OdometryCalibration& calibration, const BiasedOdometry& odometry, int spans, std::mt19937& rng) {
  std::normal_distribution<double> noise(0.0, 1.0);
  for (int i = 0; i < spans; ++i) {
    const Pose2 truth = i % 4 == 3 ? Pose2(0.0, 0.0, (i % 8 == 3 ? 0.5 : -0.5)) : Pose2(2.0, 0.0, 0.0);
    const Pose2 matched(truth.x() + 0.005 * noise(rng), truth.y() + 0.005 * noise(rng),
                        truth.theta() + 0.001 * noise(rng));
    calibration.Observe(odometry.Of(truth), matched);
  }
}

OdometryCalibrationOptions On() {
  OdometryCalibrationOptions options;
  options.enabled = true;
  return options;
}

TEST(OdometryCalibration, RecoversTheScalesAndTheDrift) {
  OdometryCalibration calibration(On());
  const BiasedOdometry odometry;
  std::mt19937 rng(7);
  Drive(calibration, odometry, 200, rng);
  // Correct() inverts the odometry's model: truth = s_t o_t, θ = s_r o_θ + d |o|.
  EXPECT_NEAR(calibration.translation_scale(), 1.0 / 1.01, 0.001);
  EXPECT_NEAR(calibration.rotation_scale(), 1.0 / 0.99, 0.003);
  EXPECT_NEAR(calibration.drift_radians_per_meter(), -0.5 * kDegree / 1.01, 0.0005);
  // A corridor's 50 m driven on the corrected odometry ends within centimetres, not 0.5 m and
  // 25 degrees off.
  Pose2 corrected, read;
  for (int i = 0; i < 500; ++i) {
    corrected = corrected * calibration.Correct(odometry.Of(Pose2(0.1, 0.0, 0.0)));
    read = read * odometry.Of(Pose2(0.1, 0.0, 0.0));
  }
  EXPECT_GT((read.translation() - Eigen::Vector2d(50.0, 0.0)).norm(), 5.0);
  EXPECT_LT((corrected.translation() - Eigen::Vector2d(50.0, 0.0)).norm(), 0.3);
  EXPECT_LT(std::abs(corrected.theta()), 0.5 * kDegree);
}

TEST(OdometryCalibration, FollowsABiasThatChangesAndIgnoresSlips) {
  OdometryCalibration calibration(On());
  std::mt19937 rng(3);
  BiasedOdometry before;
  Drive(calibration, before, 100, rng);
  BiasedOdometry after;
  after.translation_scale = 0.98;
  after.drift_radians_per_meter = -0.4 * kDegree;
  Drive(calibration, after, 100, rng);  // 150 m straight: five memories
  EXPECT_NEAR(calibration.translation_scale(), 1.0 / 0.98, 0.002);
  EXPECT_NEAR(calibration.drift_radians_per_meter(), 0.4 * kDegree / 0.98, 0.001);
  // A slip: the wheels turned 2 m, the robot moved 0.5 m. Not an observation of the scale.
  const double scale = calibration.translation_scale();
  EXPECT_FALSE(calibration.Observe(after.Of(Pose2(2.0, 0.0, 0.0)), Pose2(0.5, 0.0, 0.0)));
  EXPECT_EQ(calibration.translation_scale(), scale);
  // Standing still says nothing.
  EXPECT_FALSE(calibration.Observe(Pose2(), Pose2(0.001, 0.0, 0.0)));
}

TEST(OdometryCalibration, StartsAtNoErrorAndCanBeSwitchedOff) {
  OdometryCalibration fresh(On());
  const Pose2 increment(0.3, -0.02, 0.1);
  const Pose2 same = fresh.Correct(increment);
  EXPECT_DOUBLE_EQ(same.x(), increment.x());
  EXPECT_DOUBLE_EQ(same.theta(), increment.theta());
  OdometryCalibration off;  // the default
  std::mt19937 rng(1);
  Drive(off, BiasedOdometry{}, 50, rng);
  EXPECT_EQ(off.observations(), 0u);
  EXPECT_DOUBLE_EQ(off.Correct(increment).x(), increment.x());
}

TEST(OdometryCalibration, OptionsAreValidated) {
  OdometryCalibrationOptions options;
  options.memory_meters = 0.0;
  EXPECT_THROW(OdometryCalibration{options}, std::invalid_argument);
  options = OdometryCalibrationOptions{};
  options.max_scale_error = 1.0;
  EXPECT_THROW(OdometryCalibration{options}, std::invalid_argument);
}

}  // namespace
}  // namespace raslam::registration
